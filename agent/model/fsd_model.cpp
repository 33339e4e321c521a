#include "agent/model/fsd_model.h"

#include <utility>

#include "agent/model/model_file.h"
#include "agent/nn/safetensors.h"
#include "core/error.h"
#include "core/json_reader.h"

namespace fsd::agent::model {

namespace {

// The parts a model is counted by: name prefixes, in file order.
struct Part {
  const char* name;
  std::vector<const char*> prefixes;
};
const std::vector<Part>& parts() {
  static const std::vector<Part> p = {
      {"slow.text",
       {"slow.tok_embed.", "slow.num_embed.", "slow.text_pos.", "slow.text_blocks.",
        "slow.text_norm."}},
      {"slow.vision", {"slow.patch_embed.", "slow.image_pos."}},
      {"slow.fusion", {"slow.queries", "slow.fusion_blocks.", "slow.out_norm."}},
      {"fast.sed", {"fast.sed."}},
      {"fast.aed", {"fast.aed."}},
      {"fast.dit", {"fast.dit."}},
      {"fast.add", {"fast.add."}},
  };
  return p;
}

}  // namespace

FsdModel::FsdModel(const Config& config, instructions::Tokenizer v)
    : net(config, int(v.size())), vocab(std::move(v)), config_(config) {
  net.slow.setTokenValues(vocab.tokenValues());
  normalization = fast::defaultNormalization();
  provenance = "{}";
}

FsdModel FsdModel::initialized(const Config& config, instructions::Tokenizer vocab,
                               std::uint64_t seed) {
  FsdModel m(config, std::move(vocab));
  nn::Rng rng(seed);
  m.net.init(rng);
  json::Json p = json::Json::object();
  p["made_by"] = "init";
  p["seed"] = seed;
  m.provenance = p.dump();
  return m;
}

void FsdModel::save(const std::string& path) const {
  const auto meta =
      modelMetadata(kModelSchema, configJson(config_), normalization, vocab, provenance);
  // params() lists pointers for training; saving only reads through them.
  const nn::ParamList<float> params = const_cast<FsdNet<float>&>(net).params();
  modelFileStep([&] { nn::saveModel(path, params, meta); });
}

FsdModel FsdModel::load(const std::string& path) {
  ModelFileMetadata meta = readModelMetadata(path, kModelSchema, "an agent model file");
  const Config config = parseConfig(meta.config, metadataLabel(path, "config"));
  // The architecture comes from the file's own config; its tensors must fit it exactly.
  FsdModel m(config, std::move(meta.vocab));
  m.normalization = std::move(meta.normalization);
  m.provenance = meta.provenance;
  if (modelFileStep([&] { return nn::loadModel(path, m.net.params()); }) != meta.raw)
    throw Error(path + ": the file changed while it was being read");
  return m;
}

std::vector<int> tokenizeInstruction(const instructions::Tokenizer& vocab,
                                     const std::string& instruction, int maxTokens) {
  std::vector<int> ids;
  for (std::int32_t id : vocab.encode(instruction, true)) ids.push_back(int(id));
  const std::size_t max = std::size_t(maxTokens);
  if (ids.size() > max) {
    ids.resize(max);
    ids.back() = instructions::Tokenizer::kEos;
  }
  return ids;
}

std::vector<int> FsdModel::tokenize(const std::string& instruction) const {
  return tokenizeInstruction(vocab, instruction, config_.slow.max_text_tokens);
}

void FsdModel::checkVocabulary(const instructions::Tokenizer& other, const std::string& modelLabel,
                               const std::string& otherLabel) const {
  checkSameVocabulary(vocab, other, modelLabel, otherLabel);
}

std::vector<FsdModel::PartCount> FsdModel::parameterCounts() const {
  std::vector<PartCount> out;
  for (const Part& p : parts()) out.push_back({p.name, 0});
  for (const auto& np : const_cast<FsdNet<float>&>(net).params())
    for (std::size_t i = 0; i < parts().size(); ++i)
      for (const char* prefix : parts()[i].prefixes)
        if (np.name.rfind(prefix, 0) == 0) out[i].params += np.param->size();
  return out;
}

std::int64_t FsdModel::parameterCount() const {
  return nn::countParams(const_cast<FsdNet<float>&>(net).params());
}

}  // namespace fsd::agent::model
