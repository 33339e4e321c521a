#include "agent/runtime/episode_runner.h"

#include <chrono>
#include <opencv2/core.hpp>

#include "sim/occupancy.h"

namespace fsd::agent {

bool sameFrames(const worlds::CameraConfig& a, const worlds::CameraConfig& b) {
  return a.width == b.width && a.height == b.height && a.fov_deg == b.fov_deg &&
         a.pitch_deg == b.pitch_deg;
}

RunResult runEpisode(Environment& env, Policy& policy, const sim::ResolvedEpisode& episode,
                     const RunNeeds& needs, const std::function<void(const StepView&)>& on_step,
                     MoveDisturber* disturber) {
  sim::Simulator& simulator = env.sim();
  policy.reset(policyContext(episode));
  if (disturber) disturber->reset();

  std::optional<worlds::Camera> policyCamera;
  if (policy.needsFrames()) {
    const std::optional<worlds::CameraConfig> own = policy.camera();
    if (own && !sameFrames(*own, env.config().camera)) policyCamera.emplace(*own);
  }
  const bool wantFrames = needs.frames || (policy.needsFrames() && !policyCamera);
  const bool wantDepth = needs.depth || policy.needsDepth();
  RunResult result;
  result.steps.push_back(
      simulator.reset(episode.episode.start, episode.goal(), episode.episode.max_steps));
  sim::DepthImage depth;
  cv::Mat policyFrame;
  while (true) {
    const sim::StepRecord& record = result.steps.back();
    const cv::Mat* frame = wantFrames ? &env.frame() : nullptr;
    if (wantDepth) depth = env.depth();
    if (on_step) on_step(StepView{record, frame, wantDepth ? &depth : nullptr});
    if (record.done) break;
    Observation obs;
    obs.record = &record;
    if (policyCamera) {
      env.frame(*policyCamera, simulator.pose(), policyFrame);
      obs.rgb = &policyFrame;
    } else if (policy.needsFrames()) {
      obs.rgb = frame;
    }
    obs.depth = policy.needsDepth() ? &depth : nullptr;
    // decision_ms (DESIGN.md): from "at the waypoint, the frame exists" to "action committed".
    const auto t0 = std::chrono::steady_clock::now();
    const std::optional<sim::Action> action = policy.act(obs);
    const auto t1 = std::chrono::steady_clock::now();
    if (!action) {
      result.policy_silent = true;
      break;
    }
    sim::StepRecord next = disturber ? simulator.step(*action, disturber->disturb(record, *action))
                                     : simulator.step(*action);
    policy.annotate(next);
    if (policy.timesDecisions()) {
      next.decision_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    }
    if (const auto version = policy.vlsfVersion())
      next.vlsf_version = static_cast<long long>(*version);
    result.steps.push_back(std::move(next));
  }
  result.reason = simulator.last().reason;
  return result;
}

}  // namespace fsd::agent
