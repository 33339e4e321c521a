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

class BlankFramesPolicy : public PolicyWrapper {
 public:
  // `run_camera`: the size of the frames when the policy has no camera of its own.
  BlankFramesPolicy(std::unique_ptr<Policy> inner, const worlds::CameraConfig& run_camera);

  bool needsFrames() const override { return false; }
  std::optional<sim::Action> act(const Observation& observation) override;

 private:
  cv::Mat grey_;  // CV_8UC3, empty when the policy takes no frames
};

}  // namespace fsd::agent::eval
