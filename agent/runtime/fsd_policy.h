// The FSD-VLN agent behind the Policy interface (registered as "fsd"), synchronous: at each
// waypoint where it decides, the slow system encodes the frame (rendered through the policy's
// own camera at the model's input size) and publishes VL_sf into the VLSF buffer, then the fast
// system reads the newest version and samples the next chunk of H actions with the seed
// mixSeed(seed, step). With H > 1 the chunk's actions are executed one per waypoint before the
// next call: the waypoints in between pass neither through the slow nor the fast system (in
// this synchronous mode nobody else would read their VL_sf), and their step records carry the
// version their chunk was sampled with. The asynchronous runtime comes with a later issue.
//
// It sees what a learned policy may see (agent/runtime/policy.h): the instruction (the context),
// its frames, its own poses relative to the start and its executed actions (fast::ProgressTracker
// over the step records) — never the goal or the reference.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>

#include "agent/fast/fast_system.h"
#include "agent/fast/state.h"
#include "agent/model/fsd_model.h"
#include "agent/runtime/policy.h"
#include "agent/slow/slow_system.h"
#include "agent/slow/vlsf_buffer.h"

namespace fsd::agent {

class FsdPolicy : public Policy {
 public:
  // The model is shared: policies for several episodes may fly one model. `seed` seeds the
  // fast system's noise, so that a run is reproducible from it.
  FsdPolicy(std::shared_ptr<const model::FsdModel> model, std::uint64_t seed = 0,
            int sampleSteps = 0);

  std::string name() const override { return "fsd"; }
  bool needsFrames() const override { return true; }
  // The default camera (90 deg, pitch -10) at the model's image_size, square.
  std::optional<worlds::CameraConfig> camera() const override;
  bool timesDecisions() const override { return true; }
  // Encodes the instruction once for the episode (text and the fusion blocks' keys/values).
  void reset(const PolicyContext& context) override;
  std::optional<sim::Action> act(const Observation& observation) override;
  std::optional<std::uint64_t> vlsfVersion() const override;

  const model::FsdModel& model() const { return *model_; }

 private:
  std::shared_ptr<const model::FsdModel> model_;
  std::uint64_t seed_;
  slow::TextCache<float> text_;
  std::unique_ptr<slow::VlsfBuffer> buffer_;  // one per episode: versions start at 1
  slow::VlsfSnapshot snapshot_;
  fast::FastInference fast_;
  fast::ProgressTracker tracker_;
  std::deque<sim::Action> chunk_;  // the rest of the current chunk (H > 1)
  std::uint64_t version_ = 0;      // the VL_sf version the current chunk was sampled with
};

// The registry's factory: loads options.model_path (fsd::Error naming the file for a bad one),
// checks it against options.dataset_vocab_path when given (FsdModel::checkVocabulary).
std::unique_ptr<Policy> makeFsdPolicy(const PolicyOptions& options);

}  // namespace fsd::agent
