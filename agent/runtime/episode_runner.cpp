#include "agent/runtime/episode_runner.h"

#include <opencv2/core.hpp>

#include "sim/occupancy.h"

namespace fsd::agent {

RunResult runEpisode(Environment& env, Policy& policy, const sim::ResolvedEpisode& episode,
                     const RunNeeds& needs, const std::function<void(const StepView&)>& on_step) {
  sim::Simulator& simulator = env.sim();
  policy.reset(episode.episode);

  const bool wantFrames = needs.frames || policy.needsFrames();
  const bool wantDepth = needs.depth || policy.needsDepth();
  RunResult result;
  const sim::StepRecord* record =
      &simulator.reset(episode.episode.start, episode.goal(), episode.episode.max_steps);
  sim::DepthImage depth;
  while (true) {
    const cv::Mat* frame = wantFrames ? &env.frame() : nullptr;
    if (wantDepth) depth = env.depth();
    if (on_step) on_step(StepView{*record, frame, wantDepth ? &depth : nullptr});
    if (record->done) break;
    Observation obs;
    obs.record = record;
    obs.rgb = policy.needsFrames() ? frame : nullptr;
    obs.depth = policy.needsDepth() ? &depth : nullptr;
    const std::optional<sim::Action> action = policy.act(obs);
    if (!action) {
      result.policy_silent = true;
      break;
    }
    record = &simulator.step(*action);
  }
  result.steps = simulator.records();
  result.reason = simulator.last().reason;
  return result;
}

}  // namespace fsd::agent
