# agent/nn, agent/slow, agent/fast and agent/model are targets of their own; everything else
# under agent/ is this library.
fsd_add_module(NAME agent DIR ${CMAKE_CURRENT_SOURCE_DIR} EXCLUDE "/agent/(nn|slow|fast|model)/"
  PUBLIC_DEPS sim render instructions nn
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgcodecs opencv_videoio Threads::Threads)
if(FSDVLN_NATIVE)
  target_compile_definitions(agent PRIVATE FSDVLN_NATIVE_BUILD)
endif()
# The bench suites fall back on the source tree's example worlds.
target_compile_definitions(agent PRIVATE FSDVLN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
