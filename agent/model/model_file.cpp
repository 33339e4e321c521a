#include "agent/model/model_file.h"

#include "agent/fast/normalization_json.h"
#include "agent/nn/safetensors.h"
#include "core/json_reader.h"

namespace fsd::agent::model {

std::string metadataLabel(const std::string& path, const std::string& key) {
  return path + " (metadata \"" + key + "\")";
}

const std::string& requireMetadata(const std::map<std::string, std::string>& meta,
                                   const std::string& path, const std::string& key) {
  const auto it = meta.find(key);
  if (it == meta.end())
    throw Error(path + ": __metadata__: expected a \"" + key + "\" entry, got none");
  return it->second;
}

void requireSchema(const std::map<std::string, std::string>& meta, const std::string& path,
                   const char* schema, const std::string& what) {
  const auto it = meta.find("fsdvln");
  if (it == meta.end())
    throw Error(path + ": __metadata__: expected \"fsdvln\": \"" + schema + "\" (" + what +
                "), got no \"fsdvln\" entry");
  if (it->second != schema)
    throw Error(path + ": __metadata__/fsdvln: expected \"" + schema + "\", got \"" +
                printable(it->second, 200) + "\"");
}

std::map<std::string, std::string> modelMetadata(const char* schema, const std::string& config,
                                                 const fast::Normalization& normalization,
                                                 const instructions::Tokenizer& vocab,
                                                 const std::string& provenance) {
  std::map<std::string, std::string> meta;
  meta["fsdvln"] = schema;
  meta["config"] = config;
  meta["normalization"] = fast::normalizationJson(normalization);
  meta["vocab"] = vocab.toJson();
  meta["provenance"] = provenance;
  return meta;
}

ModelFileMetadata readModelMetadata(const std::string& path, const char* schema,
                                    const std::string& what) {
  std::map<std::string, std::string> raw =
      modelFileStep([&] { return nn::readSafetensors(path).metadata; });
  requireSchema(raw, path, schema, what);
  const std::string config = requireMetadata(raw, path, "config");
  instructions::Tokenizer vocab = instructions::Tokenizer::fromJson(
      requireMetadata(raw, path, "vocab"), metadataLabel(path, "vocab"));
  fast::Normalization norm = fast::parseNormalization(requireMetadata(raw, path, "normalization"),
                                                      metadataLabel(path, "normalization"));
  const std::string provenance = requireMetadata(raw, path, "provenance");
  const std::string provenanceLabel = metadataLabel(path, "provenance");
  if (!json::parse(provenance, provenanceLabel).is_object())
    throw Error(provenanceLabel + ": expected a JSON object");
  return {std::move(raw), config, std::move(vocab), std::move(norm), provenance};
}

void checkSameVocabulary(const instructions::Tokenizer& mine, const instructions::Tokenizer& other,
                         const std::string& modelLabel, const std::string& otherLabel) {
  const std::string head = modelLabel + ": vocabulary differs from " + otherLabel + "'s: ";
  if (other.size() != mine.size())
    throw Error(head + std::to_string(mine.size()) + " tokens in the model, " +
                std::to_string(other.size()) + " in " + otherLabel);
  for (std::size_t i = 0; i < mine.size(); ++i) {
    const auto id = std::int32_t(i);
    if (mine.token(id) != other.token(id))
      throw Error(head + "token " + std::to_string(i) + " is \"" + printable(mine.token(id), 80) +
                  "\" in the model, \"" + printable(other.token(id), 80) + "\" in " + otherLabel);
  }
}

}  // namespace fsd::agent::model
