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
  std::map<std::string, std::string> meta;
  meta["fsdvln"] = kBaselineModelSchema;
  meta["config"] = configJson(config_);
  meta["normalization"] = fast::normalizationJson(normalization);
  meta["vocab"] = vocab.toJson();
  meta["provenance"] = provenance;
  const nn::ParamList<float> p = const_cast<BaselineModel*>(this)->params();
  model::modelFileStep([&] { nn::saveModel(path, p, meta); });
}

BaselineModel BaselineModel::load(const std::string& path) {
  using model::metadataLabel;
  using model::requireMetadata;
  const std::map<std::string, std::string> meta =
      model::modelFileStep([&] { return nn::readSafetensors(path).metadata; });
  model::requireSchema(meta, path, kBaselineModelSchema, "a baseline model file");
  const Config config =
      parseConfig(requireMetadata(meta, path, "config"), metadataLabel(path, "config"));
  instructions::Tokenizer vocab = instructions::Tokenizer::fromJson(
      requireMetadata(meta, path, "vocab"), metadataLabel(path, "vocab"));
  fast::Normalization norm = fast::parseNormalization(requireMetadata(meta, path, "normalization"),
                                                      metadataLabel(path, "normalization"));
  const std::string& provenance = requireMetadata(meta, path, "provenance");
  if (!json::parse(provenance, metadataLabel(path, "provenance")).is_object())
    throw Error(metadataLabel(path, "provenance") + ": expected a JSON object");
  BaselineModel m(config, std::move(vocab));
  m.normalization = std::move(norm);
  m.provenance = provenance;
  if (model::modelFileStep([&] { return nn::loadModel(path, m.params()); }) != meta)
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
