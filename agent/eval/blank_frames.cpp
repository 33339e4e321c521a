#include "agent/eval/blank_frames.h"

namespace fsd::agent::eval {

BlankFramesPolicy::BlankFramesPolicy(std::unique_ptr<Policy> inner,
                                     const worlds::CameraConfig& run_camera)
    : PolicyWrapper(std::move(inner)) {
  if (this->inner().needsFrames()) {
    const worlds::CameraConfig c = this->inner().camera().value_or(run_camera);
    grey_ = cv::Mat(c.height, c.width, CV_8UC3, cv::Scalar::all(kBlankFrameLevel));
  }
}

std::optional<sim::Action> BlankFramesPolicy::act(const Observation& observation) {
  Observation blank = observation;
  blank.rgb = grey_.empty() ? nullptr : &grey_;
  return PolicyWrapper::act(blank);
}

}  // namespace fsd::agent::eval
