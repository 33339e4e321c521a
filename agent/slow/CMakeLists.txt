# The slow system (namespace fsd::agent::slow): instruction tokens + RGB frame -> VL_sf, and the
# VLSF buffer. Frames come in as RGB bytes, so the library needs neither OpenCV nor GL.
fsd_add_module(NAME slow DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS nn core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
