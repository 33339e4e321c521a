# agent/nn is its own target (Eigen only); everything else under agent/ is this library.
fsd_add_module(NAME agent DIR ${CMAKE_CURRENT_SOURCE_DIR} EXCLUDE "/agent/nn/"
  PUBLIC_DEPS sim render instructions nn
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgcodecs opencv_videoio Threads::Threads)
