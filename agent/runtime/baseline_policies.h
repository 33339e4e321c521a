// The baselines behind the Policy interface (registered as "random", "reactive", "seq2seq",
// "cma"; "blind" is fsd's, fsd_policy.cpp), each flying a baseline model file
// (agent/baselines/baseline_model.h). They see what fsd sees: the instruction, their frames
// (through their own camera at the model's input size), their state from the step records
// (fast::ProgressTracker) and, for the recurrent ones, the action executed last; the next
// action is the logits' argmax. `random` draws from Rng(seed): stop with the model's
// probability, otherwise one of the 7 moves uniformly.
#pragma once

#include <memory>
#include <optional>

#include "agent/baselines/baseline_model.h"
#include "agent/fast/state.h"
#include "agent/runtime/policy.h"
#include "core/random.h"

namespace fsd::agent {

class BaselinePolicy : public Policy {
 public:
  BaselinePolicy(std::shared_ptr<const baselines::BaselineModel> model, std::uint64_t seed);
  std::string name() const override;
  bool needsFrames() const override;
  std::optional<worlds::CameraConfig> camera() const override;
  bool timesDecisions() const override { return true; }
  void reset(const PolicyContext& context) override;
  std::optional<sim::Action> act(const Observation& observation) override;

 private:
  std::shared_ptr<const baselines::BaselineModel> model_;
  std::uint64_t seed_;
  Rng rng_{0};
  fast::ProgressTracker tracker_;
  std::vector<int> tokens_;
  std::optional<baselines::RecurrentNet<float>> net_;  // the episode's own copy (it caches)
  slow::TextCache<float> text_;
};

// The registry's factory for policy `name`: options.baseline, or options.model_path loaded;
// a model of another baseline, or of another vocabulary than the data set's: fsd::Error.
std::unique_ptr<Policy> makeBaselinePolicy(const std::string& name, const PolicyOptions& options);

}  // namespace fsd::agent
