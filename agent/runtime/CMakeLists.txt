# The runtime: policies and their registry, the environment, the episode runner, the run
# recorder, scenarios and playback. The target keeps the name `agent`: it is what tools, bench
# and the tests link for "the agent".
fsd_add_module(NAME agent DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS sim render instructions nn
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgcodecs opencv_videoio)
