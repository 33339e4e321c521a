# The neural core depends on Eigen alone (DESIGN.md).
fsd_add_module(NAME nn DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS Eigen3::Eigen)
