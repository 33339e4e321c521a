# The fast system (namespace fsd::agent::fast): SED, AED, the DiT, ADD, the action vectors and
# their thresholds, normalisation and DDIM sampling. sim/ gives the action set only.
fsd_add_module(NAME fast DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS nn core sim
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
