# Both systems as one model (namespace fsd::agent::model): the configuration file, the whole
# network's forward and backward passes, and the one safetensors file with the vocabulary.
fsd_add_module(NAME model DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_DEPS slow fast instructions
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
