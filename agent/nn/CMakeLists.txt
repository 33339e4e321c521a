# The neural core depends on core and Eigen alone (DESIGN.md); nlohmann/json is private, for the
# model files' header (core/json_reader.h is included only from .cpp files).
fsd_add_module(NAME nn DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS core Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
