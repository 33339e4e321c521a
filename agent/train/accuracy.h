// Teacher-forced next-action accuracy: at every waypoint of a set of episodes the model gets
// the reference's state, previous actions and frame (teacher forcing: never its own mistakes)
// and its fast system samples the next action, which is compared with the reference action.
// The quick check of what training learned (the learning test, `fsdvln train`'s summary);
// flying the episodes (`fsdvln eval`) is the measure.
#pragma once

#include <cstdint>
#include <vector>

#include "agent/model/fsd_model.h"
#include "agent/train/frames.h"
#include "agent/train/samples.h"

namespace fsd::agent::train {

struct Accuracy {
  long long samples = 0, correct = 0;
  double rate() const { return samples > 0 ? double(correct) / double(samples) : 0; }
};

// frames: the episodes' frames, or nullptr for every frame a constant mid-grey (128);
// blankInstruction: the instruction replaced by the empty one (<bos> <eos>). The sampling seed
// of waypoint t of episode e is mixSeed(mixSeed(seed, e), t).
Accuracy teacherForcedAccuracy(const model::FsdModel& model, const TrainData& data,
                               const std::vector<int>& episodes, const FrameStore* frames,
                               bool blankInstruction, std::uint64_t seed);

}  // namespace fsd::agent::train
