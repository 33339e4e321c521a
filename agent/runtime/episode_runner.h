// The episode runner: resets the simulator, then asks the policy for actions until the episode
// ends (stop, collision, step limit, out of bounds) or the policy falls silent. It renders a
// frame or casts depth only when the policy or the caller (a run dump) needs one.
#pragma once

#include <functional>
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
  const sim::StepRecord& record;
  const cv::Mat* frame = nullptr;
  const sim::DepthImage* depth = nullptr;
};

struct RunResult {
  std::vector<sim::StepRecord> steps;            // step 0 first
  sim::EndReason reason = sim::EndReason::None;  // None: the policy fell silent first
  bool policy_silent = false;
};

// Resets the policy with the episode and the simulator to its start, goal and step limit; calls
// `on_step` once per waypoint, step 0 included, in order.
RunResult runEpisode(Environment& env, Policy& policy, const sim::ResolvedEpisode& episode,
                     const RunNeeds& needs = {},
                     const std::function<void(const StepView&)>& on_step = {});

}  // namespace fsd::agent
