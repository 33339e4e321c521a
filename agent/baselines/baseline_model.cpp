#include "agent/baselines/baseline_model.h"

#include "agent/model/fsd_model.h"
#include "agent/model/model_file.h"
#include "agent/nn/safetensors.h"
#include "core/error.h"
#include "core/json_reader.h"

namespace fsd::agent::baselines {

BaselineModel::BaselineModel(const Config& config, instructions::Tokenizer v)
    : vocab(std::move(v)), config_(config) {
  checkConfig(config, "baseline config");
  const int V = int(vocab.size());
  if (isRecurrent(config.kind)) recurrent.emplace(config, V);
  if (config.kind == Kind::Reactive) {
    reactive.emplace(config, V);
    reactive->slow.setTokenValues(vocab.tokenValues());
  }
  stop_.resize({1});
  normalization = fast::defaultNormalization();
}

BaselineModel BaselineModel::initialized(const Config& config, instructions::Tokenizer vocab,
                                         std::uint64_t seed) {
  BaselineModel m(config, std::move(vocab));
  nn::Rng rng(seed);
  if (m.recurrent) m.recurrent->init(rng);
  if (m.reactive) m.reactive->init(rng);
  m.setStopProbability(1.0 / 24);
  json::Json p = json::Json::object();
  p["made_by"] = "init";
  p["seed"] = seed;
  m.provenance = p.dump();
  return m;
}

nn::ParamList<float> BaselineModel::params() {
  if (recurrent) return recurrent->params();
  if (reactive) return reactive->params();
  return {{"random.stop_probability", &stop_}};
}

std::int64_t BaselineModel::parameterCount() const {
  return nn::countParams(const_cast<BaselineModel*>(this)->params());
}

void BaselineModel::save(const std::string& path) const {
  const auto meta = model::modelMetadata(kBaselineModelSchema, configJson(config_), normalization,
                                         vocab, provenance);
  const nn::ParamList<float> p = const_cast<BaselineModel*>(this)->params();
  model::modelFileStep([&] { nn::saveModel(path, p, meta); });
}

BaselineModel BaselineModel::load(const std::string& path) {
  model::ModelFileMetadata meta =
      model::readModelMetadata(path, kBaselineModelSchema, "a baseline model file");
  const Config config = parseConfig(meta.config, model::metadataLabel(path, "config"));
  BaselineModel m(config, std::move(meta.vocab));
  m.normalization = std::move(meta.normalization);
  m.provenance = meta.provenance;
  if (model::modelFileStep([&] { return nn::loadModel(path, m.params()); }) != meta.raw)
    throw Error(path + ": the file changed while it was being read");
  if (config.kind == Kind::Random) {
    const double p = m.stopProbability();
    if (!(p > 0 && p <= 1))
      throw Error(path +
                  ": tensor random.stop_probability: expected a probability in (0, 1], got " +
                  json::Json(p).dump());
  }
  return m;
}

std::vector<int> BaselineModel::tokenize(const std::string& instruction) const {
  return model::tokenizeInstruction(vocab, instruction, config_.maxTextTokens());
}

}  // namespace fsd::agent::baselines
