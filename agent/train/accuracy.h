// Teacher-forced next-action accuracy: at every waypoint of a set of episodes the model gets
// the reference's state, previous actions and frame (teacher forcing: never its own mistakes)
// and its fast system samples the next action, which is compared with the reference action.
// With several seeds per waypoint it also measures how much the diffusion sampling spreads.
// The quick check of what training learned (the learning test, `fsdvln model accuracy`);
// flying the episodes (`fsdvln eval`) is the measure.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "agent/model/fsd_model.h"
#include "agent/train/frames.h"
#include "agent/train/samples.h"

namespace fsd::agent::train {

struct AccuracyOptions {
  const FrameStore* frames = nullptr;  // nullptr: every frame a constant mid-grey (128)
  bool blank_instruction = false;      // the instruction replaced by the empty one
  int seeds = 1;                       // samples per waypoint
  int sample_steps = 0;                // DDIM passes, 0 = the model's K
  int threads = 1;
  std::uint64_t seed =
      0;  // waypoint t of episode e, sample j: mixSeed(mixSeed(mixSeed(seed, e), t), j)
};

struct Accuracy {
  long long samples = 0, correct = 0;  // every seed's sample counts
  // Over waypoints: the mean fraction of a waypoint's seeds that decode to its most frequent
  // action, and the mean standard deviation of the sampled vectors per action dimension
  // (physical units: forward_m, yaw_deg, climb_m, stop). 1 and 0 with one seed.
  double agreement = 1;
  std::array<double, fast::kActionDim> spread{};
  long long waypoints = 0;
  double rate() const { return samples > 0 ? double(correct) / double(samples) : 0; }
};

// The same numbers with any thread count (episodes are summed in order).
Accuracy teacherForcedAccuracy(const model::FsdModel& model, const TrainData& data,
                               const std::vector<int>& episodes, const AccuracyOptions& options);

}  // namespace fsd::agent::train
