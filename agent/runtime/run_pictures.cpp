#include "agent/runtime/run_pictures.h"

#include "render/montage.h"
#include "render/top_down_map.h"
#include "worlds/describe.h"

namespace fsd::agent {
namespace {

worlds::Vec2 xy(const worlds::Vec3& p) {
  return {p.x, p.y};
}

}  // namespace

cv::Mat drawRunTopdown(const worlds::World& world, const sim::ResolvedEpisode& episode,
                       const std::vector<sim::StepRecord>& steps) {
  render::MapOverlay overlay;
  for (const sim::FilePose& p : episode.episode.reference_path) {
    overlay.reference_path.push_back(xy(p.position));
  }
  for (const sim::StepRecord& r : steps) {
    overlay.executed_path.push_back(xy(r.position));
    if (r.contact) overlay.collisions.push_back(xy(r.contact->point));
  }
  if (!steps.empty()) {
    overlay.start = xy(steps.front().position);
    overlay.start_yaw = worlds::degToRad(steps.front().yaw_deg);
  }
  if (const auto goal = episode.goal()) {
    overlay.goal = xy(goal->position);
    overlay.goal_radius_m = goal->radius_m;
  }
  return render::TopDownMap(world, {}).draw(overlay);
}

cv::Mat drawRunMontage(const sim::Episode& episode, const std::vector<sim::StepRecord>& steps,
                       const std::vector<cv::Mat>& frames) {
  std::vector<int> clauseFirsts;
  for (const sim::Clause& c : episode.clauses) clauseFirsts.push_back(c.first);
  const int last = static_cast<int>(steps.size()) - 1;
  std::vector<cv::Mat> tiles;
  std::vector<render::MontageCaption> captions;
  for (int step : render::selectMontageSteps(last, clauseFirsts)) {
    if (step >= static_cast<int>(frames.size()) || frames[step].empty()) continue;
    const sim::StepRecord& r = steps[step];
    render::MontageCaption cap;
    cap.step = step;
    cap.action = r.action ? sim::toString(*r.action) : "";
    // The safety shield flew this instead of what the policy proposed.
    if (r.intervention)
      cap.action += std::string(" (shield: ") + sim::toString(r.intervention->proposed) + ")";
    for (const sim::Clause& c : episode.clauses) {
      if (c.first + 1 == step) cap.note = c.text;
    }
    if (r.collided) cap.note = "collision";
    const bool saysItself =
        r.reason == sim::EndReason::Collision || r.reason == sim::EndReason::Stop;
    if (step == last && r.done && !saysItself && cap.note.empty()) {
      cap.note = sim::toString(r.reason);
    }
    tiles.push_back(frames[step]);
    captions.push_back(cap);
  }
  return render::drawMontage(tiles, captions, episode.instruction);
}

cv::Mat drawEpisodeMap(const worlds::World& world, const sim::Episode& episode, int size_px) {
  render::MapConfig config;
  config.size_px = size_px;
  render::MapOverlay overlay;
  for (const sim::FilePose& p : episode.reference_path) {
    overlay.reference_path.push_back(xy(p.position));
  }
  overlay.start = xy(episode.start.position);
  overlay.start_yaw = worlds::degToRad(episode.start.yaw_deg);
  overlay.goal = xy(episode.goal.position);
  overlay.goal_radius_m = episode.goal.radius_m;
  return render::TopDownMap(world, config).draw(overlay);
}

}  // namespace fsd::agent
