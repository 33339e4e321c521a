#include "agent/nn/lora.h"

namespace fsd::nn {

namespace {
bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

template <typename T>
int addLora(const LinearList<T>& layers, const LoraConfig& config, Rng& rng) {
  int n = 0;
  for (const auto& [name, layer] : layers) {
    bool match = config.targets.empty();
    for (const auto& t : config.targets) match = match || endsWith(name, t);
    if (!match) continue;
    layer->enableLora(config.rank, config.alpha, rng);
    ++n;
  }
  return n;
}

template <typename T>
void mergeLora(const LinearList<T>& layers) {
  for (const auto& entry : layers) entry.second->mergeLora();
}

template <typename T>
int freezeAllButLora(const ParamList<T>& params) {
  int trainable = 0;
  for (const auto& p : params) {
    const bool adapter = p.name.find("lora_") != std::string::npos;
    p.param->frozen = !adapter;
    trainable += adapter;
  }
  return trainable;
}

template int addLora<float>(const LinearList<float>&, const LoraConfig&, Rng&);
template int addLora<double>(const LinearList<double>&, const LoraConfig&, Rng&);
template void mergeLora<float>(const LinearList<float>&);
template void mergeLora<double>(const LinearList<double>&);
template int freezeAllButLora<float>(const ParamList<float>&);
template int freezeAllButLora<double>(const ParamList<double>&);

}  // namespace fsd::nn
