# The runtime: policies and their registry, the environment, the episode runner, the run
# recorder, scenarios and playback. The target keeps the name `agent`: it is what tools, bench
# and the tests link for "the agent". An object library: policies register by name from their
# own files (fsd_policy.cpp), which nothing else names; a target that links `agent` gets them all.
fsd_add_module(NAME agent DIR ${CMAKE_CURRENT_SOURCE_DIR} OBJECT
  PUBLIC_DEPS sim render instructions nn model baselines
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgcodecs opencv_videoio)
