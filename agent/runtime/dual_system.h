// The dual-system runtime (paper Sec. 3.2, Algorithm 1; docs/internals/runtime.md): the FSD-VLN
// agent flown with its slow system (frame -> VL_sf, published into the VLSF buffer) and its fast
// system (newest VL_sf -> next action chunk) as separate roles beside the environment (moves,
// renders each waypoint's frame). Three modes:
//   lockstep  at each waypoint the slow update lands, then the fast system samples: the
//             synchronous reference. Deterministic.
//   virtual   the asynchronous schedule on the simulated clock with declared latencies (slow ms
//             per frame, fast ms per denoising pass), single-threaded: the staleness `async`
//             has, deterministic, at any model size. Zero latencies give the lockstep run.
//   async     real threads on the wall clock: the environment on the calling thread (its GL
//             context is bound to it), the slow and the fast system on their own. Flights take
//             their simulated time times a time scale; frames reach the slow thread through a
//             latest-wins mailbox.
// The schedule of both asynchronous modes: the fast system starts the decision for waypoint t
// once the action before it is committed and the arrival time at t is known, just in time to
// finish its K passes as the UAV arrives (the latest start that does not make it hover), with
// the newest VL_sf; before each pass it takes a newer VL_sf if one was published (Algorithm 1),
// and with `fresh` it waits before its last pass for the VL_sf of waypoint t's own frame. A
// decision committed before arrival costs the UAV nothing (decision_ms 0, hover_s 0).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/runtime/episode_runner.h"

namespace fsd::agent::model {
class FsdModel;
}

namespace fsd::agent {

enum class DualMode { Lockstep, Virtual, Async };
const char* toString(DualMode mode);  // "lockstep", "virtual", "async"
std::optional<DualMode> parseDualMode(const std::string& word);
inline constexpr const char* kDualModeNames = "async, lockstep, virtual";

// The declared latencies' defaults: `fsdvln bench agent` on the 2-core development machine at
// the shipped model's sizes (agent.slow_ms_per_frame, agent.fast_ms_per_call / K), rounded up.
inline constexpr double kDefaultSlowMs = 0.6;
inline constexpr double kDefaultFastPassMs = 0.12;

struct DualSystemConfig {
  DualMode mode = DualMode::Lockstep;
  std::uint64_t seed = 0;  // the chunk sampled for waypoint t uses mixSeed(seed, t)
  int sample_steps = 0;    // DDIM passes per decision, 0 = the model's K
  // async and virtual: wait for the VL_sf of the waypoint's own frame before the last pass.
  bool fresh = false;
  double time_scale = 0.01;                  // async: wall seconds per simulated second of flight
  double slow_ms = kDefaultSlowMs;           // virtual: declared, per frame
  double fast_pass_ms = kDefaultFastPassMs;  // virtual: declared, per denoising pass
  // The slow system sees a constant mid-grey frame instead of each rendered one (the blind
  // ablation); nothing is rendered for it.
  bool blank_frames = false;
  bool events = false;  // async: keep the event log (RunResult::events)
  // async: an extra sleep per frame in the slow system, as if it were that much slower (tests).
  double slow_delay_ms = 0;
  // Checked between waypoints (and while flying in async): when it turns true the run stops,
  // joins its threads and throws fsd::Error "interrupted".
  const std::atomic<bool>* cancel = nullptr;
};

// Throws fsd::Error naming the field for a value out of range (time_scale (0, 100], latencies
// 0-100000 ms, slow_delay_ms 0-100000).
void checkDualSystemConfig(const DualSystemConfig& config);

// One run of the fsd model in one of the modes, with the episode runner's contract: resets the
// simulator to the episode, calls `on_step` once per waypoint in order (step 0 included), and
// returns the records. Records: vlsf_version, vlsf_age_steps and hover_s always; decision_ms
// declared (virtual), measured (async) or measured and kept apart for timing.jsonl (lockstep:
// RunResult::decisions_in_records false).
RunResult runDualSystem(Environment& env, std::shared_ptr<const model::FsdModel> model,
                        const sim::ResolvedEpisode& episode, const DualSystemConfig& config,
                        const RunNeeds& needs = {},
                        const std::function<void(const StepView&)>& on_step = {});

// The measured decision latency of each action of a run of `mode`, in step order: async's from
// the records (the wall time the UAV waited), lockstep's and virtual's from the timing (the
// compute of that waypoint's slow update and fast system; virtual's records hold the declared
// schedule instead).
std::vector<double> measuredDecisionMs(const RunResult& run, DualMode mode);

}  // namespace fsd::agent
