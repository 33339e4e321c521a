fsd_add_module(NAME worlds DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
