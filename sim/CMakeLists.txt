fsd_add_module(NAME sim DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS worlds
  PRIVATE_DEPS PkgConfig::BULLET octomap nlohmann_json::nlohmann_json)
