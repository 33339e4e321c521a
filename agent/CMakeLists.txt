# agent/nn is its own target (Eigen only); everything else under agent/ is this library.
fsd_add_module(NAME agent DIR ${CMAKE_CURRENT_SOURCE_DIR} EXCLUDE "/agent/nn/"
  PUBLIC_DEPS sim render instructions nn
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgcodecs opencv_videoio Threads::Threads)
if(FSDVLN_NATIVE)
  target_compile_definitions(agent PRIVATE FSDVLN_NATIVE_BUILD)
endif()
# The bench suites fall back on the source tree's example worlds.
target_compile_definitions(agent PRIVATE FSDVLN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
