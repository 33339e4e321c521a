# The `dataset stats` figure is drawn by core/chart.h, which keeps OpenCV to itself.
fsd_add_module(NAME instructions DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS sim
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
