#include "agent/runtime/episode_runner.h"

#include <opencv2/core.hpp>

#include "sim/occupancy.h"

namespace fsd::agent {

RunResult runEpisode(Environment& env, Policy& policy, const EpisodeSpec& spec,
                     const RunNeeds& needs, const std::function<void(const StepView&)>& on_step) {
  sim::Simulator& simulator = env.sim();
  EpisodeContext context;
  context.instruction = spec.instruction;
  context.start = spec.start;
  context.goal = spec.goal;
  context.episode = spec.episode;
  policy.reset(context);

  const bool wantFrames = needs.frames || policy.needsFrames();
  const bool wantDepth = needs.depth || policy.needsDepth();
  RunResult result;
  const sim::StepRecord* record = &simulator.reset(spec.start, spec.goal, spec.max_steps);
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
