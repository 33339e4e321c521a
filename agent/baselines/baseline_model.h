// A baseline as one file, as FsdModel is one for fsd (agent/model/fsd_model.h): safetensors,
// every parameter F32 under its name, and in `__metadata__`
//   fsdvln         "fsdvln.baseline_model/1"
//   config         the fsdvln.baseline_config/1 text (which baseline, its sizes)
//   normalization  the state statistics it was trained with (fast/actions.h)
//   vocab          the fsdvln.vocab/1 text
//   provenance     a JSON object: how it was made
//   format         "pt"
// The random policy's one parameter is `random.stop_probability` [1]: the train split's stops
// per action.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "agent/baselines/nets.h"
#include "agent/fast/actions.h"
#include "instructions/tokenizer.h"

namespace fsd::agent::baselines {

inline constexpr const char* kBaselineModelSchema = "fsdvln.baseline_model/1";

class BaselineModel {
 public:
  // An untrained model (weights from Rng(seed); random: stop probability 1/24).
  static BaselineModel initialized(const Config& config, instructions::Tokenizer vocab,
                                   std::uint64_t seed);
  void save(const std::string& path) const;  // atomic; the same model gives the same bytes
  // A file that is not a baseline model, is corrupt, or whose tensors do not fit its config:
  // one-line fsd::Error naming the file and the field or tensor.
  static BaselineModel load(const std::string& path);

  std::vector<int> tokenize(const std::string& instruction) const;
  const Config& config() const { return config_; }
  Kind kind() const { return config_.kind; }
  // Every parameter, in file order (the nets' own lists; random: its stop probability).
  nn::ParamList<float> params();
  std::int64_t parameterCount() const;
  double stopProbability() const { return double(stop_.value(0, 0)); }
  void setStopProbability(double p) { stop_.value(0, 0) = float(p); }

  std::optional<RecurrentNet<float>> recurrent;  // seq2seq, cma
  std::optional<ReactiveNet<float>> reactive;    // reactive
  fast::Normalization normalization;
  instructions::Tokenizer vocab;
  std::string provenance = "{}";

 private:
  BaselineModel(const Config& config, instructions::Tokenizer vocab);
  Config config_;
  nn::Parameter<float> stop_;
};

}  // namespace fsd::agent::baselines
