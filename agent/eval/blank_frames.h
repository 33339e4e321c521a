// --blank-frames: a policy flown with every frame replaced by a constant mid-grey image of the
// size it asked for, so that an evaluation measures what the instruction (and the policy's own
// state) achieves without vision. Nothing is rendered: the wrapper tells the runner it needs no
// frames and hands the policy the same grey image at every step. Depth, when the policy wants
// it, still comes from the simulator.
#pragma once

#include <memory>
#include <opencv2/core.hpp>

#include "agent/runtime/policy.h"

namespace fsd::agent::eval {

using agent::kBlankFrameLevel;  // the runtime's: the same grey in both ways of blanking

class BlankFramesPolicy : public Policy {
 public:
  // `run_camera`: the size of the frames when the policy has no camera of its own.
  BlankFramesPolicy(std::unique_ptr<Policy> inner, const worlds::CameraConfig& run_camera);

  std::string name() const override { return inner_->name(); }
  bool needsFrames() const override { return false; }
  bool needsDepth() const override { return inner_->needsDepth(); }
  bool timesDecisions() const override { return inner_->timesDecisions(); }
  void reset(const PolicyContext& context) override { inner_->reset(context); }
  std::optional<sim::Action> act(const Observation& observation) override;
  std::optional<std::uint64_t> vlsfVersion() const override { return inner_->vlsfVersion(); }
  void annotate(sim::StepRecord& record) const override { inner_->annotate(record); }

 private:
  std::unique_ptr<Policy> inner_;
  cv::Mat grey_;  // CV_8UC3, empty when the policy takes no frames
};

}  // namespace fsd::agent::eval
