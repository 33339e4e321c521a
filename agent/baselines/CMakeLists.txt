# The paper's baselines as networks and model files (namespace fsd::agent::baselines): the
# recurrent seq2seq and CMA agents, the reactive slow-system classifier, and the random policy's
# one parameter. The policies that fly them are the runtime's (agent/runtime/baseline_policies).
fsd_add_module(NAME baselines DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS model
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
