# The neural core depends on core and Eigen alone (DESIGN.md).
fsd_add_module(NAME nn DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS core Eigen3::Eigen)
