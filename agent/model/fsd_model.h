// A whole FSD-VLN agent as one file: the network of both systems, the normalisation
// statistics, the vocabulary its text embeddings were made for, and where it came from. The
// file is safetensors (agent/nn's model files): every parameter F32 under its PyTorch-style
// name, and in `__metadata__` the keys
//   fsdvln         "fsdvln.agent_model/1" (what says the file is an agent model)
//   config         the fsdvln.agent_config/1 text (model/config.h)
//   normalization  the statistics (fast/actions.h, normalizationJson)
//   vocab          the fsdvln.vocab/1 text (instructions/tokenizer.h)
//   provenance     a JSON object: how the model was made (init seed, training run, ...)
//   format         "pt", for PyTorch-side loaders
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "agent/fast/actions.h"
#include "agent/fast/fast_system.h"
#include "agent/model/config.h"
#include "agent/model/fsd_net.h"
#include "instructions/tokenizer.h"

namespace fsd::agent::model {

inline constexpr const char* kModelSchema = "fsdvln.agent_model/1";

// <bos> words <eos>, cut to maxTokens with the <eos> kept last (FsdModel::tokenize; the trainer
// tokenizes with it before a model exists).
std::vector<int> tokenizeInstruction(const instructions::Tokenizer& vocab,
                                     const std::string& instruction, int maxTokens);

class FsdModel {
 public:
  // An untrained model for `vocab`: weights from Rng(seed) (nn's initialisers, adaLN-Zero in
  // the DiT), the default normalisation, provenance {"made_by": "init", "seed": seed}.
  // Throws fsd::Error on an impossible config.
  static FsdModel initialized(const Config& config, instructions::Tokenizer vocab,
                              std::uint64_t seed);

  // Writes the one file atomically; the same model gives the same bytes.
  void save(const std::string& path) const;
  // Reads a file save() wrote. A file that is not an agent model, is truncated or corrupt, has
  // an impossible config, or tensors that do not fit its own config: one-line fsd::Error
  // naming the file and the field or tensor.
  static FsdModel load(const std::string& path);

  // The instruction as the slow system's token ids: <bos> words <eos>, cut to max_text_tokens
  // (the <eos> kept last) so that any person's instruction encodes.
  std::vector<int> tokenize(const std::string& instruction) const;
  // Throws fsd::Error "MODEL_LABEL: vocabulary differs from OTHER_LABEL's: ..." unless
  // `other` lists the same tokens in the same order.
  void checkVocabulary(const instructions::Tokenizer& other, const std::string& modelLabel,
                       const std::string& otherLabel) const;

  struct PartCount {
    std::string part;  // "slow.text", "slow.vision", "slow.fusion", "fast.sed", ...
    std::int64_t params = 0;
  };
  // Parameters per part, in the order of the file's names; their sum is every parameter.
  std::vector<PartCount> parameterCounts() const;
  std::int64_t parameterCount() const;

  // The fast system's inference path with this model's statistics; sampleSteps > 0 overrides
  // the config's K.
  fast::FastInference fastInference(int sampleSteps = 0) const {
    return fast::FastInference(net.fast, normalization, sampleSteps);
  }

  const Config& config() const { return config_; }

  FsdNet<float> net;
  fast::Normalization normalization;
  instructions::Tokenizer vocab;
  std::string provenance;  // JSON object text

 private:
  FsdModel(const Config& config, instructions::Tokenizer vocab);
  Config config_;
};

}  // namespace fsd::agent::model
