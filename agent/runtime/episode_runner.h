// The episode runner: resets the simulator, then asks the policy for actions until the episode
// ends (stop, collision, step limit, out of bounds) or the policy falls silent. It renders a
// frame or casts depth only when the policy or the caller (a run dump) needs one; a policy with
// a camera of its own gets its frame rendered through that camera, the caller through the
// environment's. Synchronous: the policy decides while the UAV waits at its waypoint.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "agent/runtime/environment.h"
#include "agent/runtime/policy.h"
#include "sim/episode.h"

namespace fsd::agent {

// What the caller needs besides what the policy asks for.
struct RunNeeds {
  bool frames = false;
  bool depth = false;
};

// One waypoint as the runner saw it; images are set only when someone needed them.
struct StepView {
  const sim::StepRecord& record;   // decision_ms and vlsf_version of the action that led here
  const cv::Mat* frame = nullptr;  // the environment's camera
  const sim::DepthImage* depth = nullptr;
};

// Measured wall times of one step's decision (timing.jsonl): the one that chose the action
// that led to `step`, split into the slow system's part and the fast system's when known.
struct StepTiming {
  int step = 0;
  std::optional<double> decision_ms, slow_ms, fast_ms;
};

// One thing that happened in an asynchronous run (events.jsonl).
struct RunEvent {
  double t_ms = 0;     // wall time since the episode began
  std::string thread;  // "env", "slow", "fast"
  std::string event;   // arrive, frame, depart, encode, publish, decide, absorb, wait, commit
  int step = 0;        // the waypoint it concerns
  std::uint64_t version = 0;  // the VL_sf version it concerns, 0 for none
};

struct RunResult {
  // Step 0 first. For a policy that timesDecisions(), step N's decision_ms is the measured wall
  // time of the act() call that chose its action (the frame already rendered), so these records
  // differ from run to run; vlsf_version is the policy's, when it has one.
  std::vector<sim::StepRecord> steps;
  sim::EndReason reason = sim::EndReason::None;  // None: the policy fell silent first
  bool policy_silent = false;
  // True when the records' decision_ms belong to the trajectory (the dual-system runtime's
  // virtual mode: declared; async: measured, the run being on the wall clock anyway); false
  // when they are measured wall times that a dump moves to timing.jsonl.
  bool decisions_in_records = false;
  std::vector<StepTiming> timing;  // measured, for timing.jsonl (the dual-system runtime)
  std::vector<RunEvent> events;    // async with events on
};

// Whether two cameras make the same image (size, field of view, pitch): then one render serves
// a policy and the run dump.
bool sameFrames(const worlds::CameraConfig& a, const worlds::CameraConfig& b);

// Disturbs the moves of a run: actuation noise and wind (agent/runtime/faults.h).
class MoveDisturber {
 public:
  virtual ~MoveDisturber() = default;
  virtual void reset() = 0;  // a new episode
  // The disturbance of `action` taken at `at` (called once per executed action, stop included).
  virtual sim::MoveDisturbance disturb(const sim::StepRecord& at, sim::Action action) = 0;
};

// Resets the policy with the episode's context (policyContext: no goal, no reference) and the
// simulator to its start, goal and step limit; calls `on_step` once per waypoint, step 0
// included, in order.
RunResult runEpisode(Environment& env, Policy& policy, const sim::ResolvedEpisode& episode,
                     const RunNeeds& needs = {},
                     const std::function<void(const StepView&)>& on_step = {},
                     MoveDisturber* disturber = nullptr);

}  // namespace fsd::agent
