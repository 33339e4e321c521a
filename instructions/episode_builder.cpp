#include "instructions/episode_builder.h"

#include <cmath>

#include "core/random.h"
#include "instructions/writer.h"

namespace fsd::instructions {

using sim::Action;
using worlds::Vec3;

namespace {

double pathLength(const std::vector<sim::FilePose>& poses) {
  double l = 0;
  for (std::size_t i = 1; i < poses.size(); ++i)
    l += norm(poses[i].position - poses[i - 1].position);
  return l;
}

bool hasTurn(const std::vector<Action>& actions) {
  for (Action a : actions) {
    if (a == Action::TurnLeft || a == Action::TurnRight) return true;
  }
  return false;
}

// A lattice altitude: 1 m (on the ground) plus whole 3 m climbs, so every start shares one set of
// levels and goals are reachable exactly.
double levelAltitude(int k) {
  return 1.0 + 3.0 * k;
}

}  // namespace

std::optional<std::vector<sim::FilePose>> replayActions(sim::Simulator& sim,
                                                        const sim::FilePose& start,
                                                        const std::vector<Action>& actions) {
  const int limit = static_cast<int>(actions.size()) + 1;
  const sim::StepRecord* r = &sim.reset(start, std::nullopt, limit);
  if (r->done) return std::nullopt;
  std::vector<sim::FilePose> poses = {{r->position, r->yaw_deg}};
  for (Action a : actions) {
    if (sim.done()) return std::nullopt;
    r = &sim.step(a);
    if (r->collided || r->reason == sim::EndReason::OutOfBounds) return std::nullopt;
    if (a != Action::Stop) poses.push_back({r->position, r->yaw_deg});
  }
  return poses;
}

EpisodeBuilder::EpisodeBuilder(sim::Simulator& sim, EpisodeConfig config)
    : sim_(sim), config_(config), planner_(sim, config.planner), landmarks_(sim, config.landmarks) {
  const auto& buildings = sim.world().buildings;
  for (std::size_t i = 0; i < buildings.size(); ++i) {
    const auto& b = buildings[i];
    if (b.shape == worlds::Shape::Tree || b.height < 8) continue;
    (b.isLandmark() ? landmark_targets_ : other_targets_).push_back(static_cast<int>(i));
  }
}

std::optional<sim::Episode> EpisodeBuilder::build(std::uint64_t seed, BuildCounters* counters) {
  BuildCounters local;
  BuildCounters& c = counters ? *counters : local;
  Rng rng(seed);
  const auto& world = sim_.world();
  const PlannerConfig& pc = planner_.config();
  const int lo_level = static_cast<int>(std::ceil((pc.min_altitude_m - 1.0) / 3.0 - 1e-9));
  const int hi_level = static_cast<int>(std::floor((pc.max_altitude_m - 1.0) / 3.0 + 1e-9));
  if (lo_level > hi_level || (landmark_targets_.empty() && other_targets_.empty()))
    return std::nullopt;

  for (int attempt = 0; attempt < config_.attempts; ++attempt) {
    ++c.attempts;
    // Target and goal beside it, visible from the goal, its description unique around it.
    const bool from_landmarks =
        !landmark_targets_.empty() &&
        (other_targets_.empty() || rng.chance(config_.landmark_target_fraction));
    const int target = rng.pick(from_landmarks ? landmark_targets_ : other_targets_);
    const auto& tb = world.buildings[static_cast<std::size_t>(target)];
    const double reach = 0.5 * std::hypot(tb.size.x, tb.size.y);
    const int top_level =
        std::max(lo_level, std::min(hi_level, static_cast<int>((0.8 * tb.height - 1) / 3)));
    Vec3 goal;
    bool goal_ok = false;
    for (int g = 0; g < 8 && !goal_ok; ++g) {
      const double theta = rng.uniform(0, 2 * worlds::kPi);
      const double r = reach + rng.uniform(config_.goal_min_gap_m, config_.goal_max_gap_m);
      goal = {tb.center.x + r * std::cos(theta), tb.center.y + r * std::sin(theta),
              levelAltitude(rng.integer(lo_level, top_level))};
      const double gap = landmarks_.distanceTo(target, goal);
      goal_ok = gap >= config_.goal_min_gap_m && gap <= config_.goal_max_gap_m + 5 &&
                planner_.validPoint(goal) && landmarks_.visible(goal, target) &&
                landmarks_.uniqueNear(target, goal);
    }
    if (!goal_ok) {
      ++c.no_goal;
      continue;
    }

    // Start over a street (anywhere free without streets), heading along it towards the goal.
    const bool ground = rng.chance(config_.ground_start_fraction);
    const int cruise_hi = ground ? std::min(hi_level, lo_level + 6) : hi_level;
    const double cruise_z = levelAltitude(rng.integer(lo_level, cruise_hi));
    Vec3 start;
    int heading = 0;
    bool start_ok = false;
    for (int s = 0; s < 30 && !start_ok; ++s) {
      worlds::Vec2 xy, along{1, 0};
      if (!world.streets.empty()) {
        const auto& st = world.streets[static_cast<std::size_t>(
            rng.integer(0, static_cast<int>(world.streets.size()) - 1))];
        const double t = rng.uniform();
        const worlds::Vec2 d = st.to - st.from;
        const double len = norm(d);
        if (len < 1) continue;
        along = (1.0 / len) * d;
        const double lateral = rng.uniform(-0.25, 0.25) * st.width;
        xy = st.from + t * d + lateral * worlds::Vec2{-along.y, along.x};
      } else {
        xy = {rng.uniform(world.bounds.min.x, world.bounds.max.x),
              rng.uniform(world.bounds.min.y, world.bounds.max.y)};
        const double a = rng.uniform(0, 2 * worlds::kPi);
        along = {std::cos(a), std::sin(a)};
      }
      const double dist = std::hypot(goal.x - xy.x, goal.y - xy.y);
      if (dist < config_.min_start_goal_m || dist > config_.max_start_goal_m) continue;
      if (dot(along, worlds::Vec2{goal.x - xy.x, goal.y - xy.y}) < 0) along = -1.0 * along;
      heading = rng.chance(0.8) ? headingOf(worlds::radToDeg(std::atan2(along.y, along.x)))
                                : rng.integer(0, 11);
      start = {xy.x, xy.y, ground ? config_.ground_altitude_m : cruise_z};
      if (ground) {
        // The column up to the cruise altitude must be clear: the climb is the reference's first
        // leg.
        Vec3 p = start;
        start_ok = sim_.inBounds(p) && sim_.clearance(p) >= pc.clearance_margin_m &&
                   !sim_.collisionWorld().overlap(p);
        while (start_ok && p.z < cruise_z - 1e-9) {
          const Vec3 q = p + Vec3{0, 0, 3};
          start_ok = sim_.clearance(q) >= pc.clearance_margin_m && sim_.checkMove(p, q).free;
          p = q;
        }
      } else {
        start_ok = planner_.validPoint(start) && !sim_.collisionWorld().overlap(start);
      }
    }
    if (!start_ok) {
      ++c.no_start;
      continue;
    }

    std::vector<Action> raw;
    PlanPose from{start, heading};
    if (ground) {
      while (from.position.z < cruise_z - 1e-9) {
        raw.push_back(Action::Ascend);
        from = applyAction(from, Action::Ascend);
      }
    }
    const auto plan = planner_.plan(from, goal);
    if (!plan) {
      ++c.no_path;
      continue;
    }
    c.expanded += plan->expanded;
    raw.insert(raw.end(), plan->actions.begin(), plan->actions.end());
    if (!hasTurn(raw) && !rng.chance(config_.straight_keep_fraction)) {
      ++c.straight;
      continue;
    }
    std::vector<Action> merged = mergeForwards(raw);
    merged.push_back(Action::Stop);
    if (static_cast<int>(merged.size()) > config_.max_steps ||
        static_cast<int>(merged.size()) < config_.min_actions) {
      ++c.bad_length;
      continue;
    }
    const sim::FilePose start_pose{start, headingYawDeg(heading)};
    auto poses = replayActions(sim_, start_pose, merged);
    if (!poses) {
      ++c.replay;
      continue;
    }
    const double length = pathLength(*poses);
    if (length < config_.min_path_m || length > config_.max_path_m) {
      ++c.bad_length;
      continue;
    }

    const sim::Goal end{poses->back().position, config_.goal_radius_m};
    return episodeFromReference(landmarks_, start_pose, std::move(merged), std::move(*poses),
                                ground, target, end, config_.max_steps, rng);
  }
  return std::nullopt;
}

sim::Episode episodeFromReference(const Landmarks& landmarks, const sim::FilePose& start,
                                  std::vector<sim::Action> merged, std::vector<sim::FilePose> poses,
                                  bool ground_start, int target, const sim::Goal& goal,
                                  int max_steps, Rng& rng) {
  Route route;
  route.actions = merged;
  route.poses = poses;
  route.ground_start = ground_start;
  route.target = target;
  const WrittenInstruction text = writeInstruction(landmarks, route, rng);

  sim::Episode e;
  e.instruction = text.text;
  e.start = start;
  e.goal = goal;
  e.reference_path = std::move(poses);
  e.reference_actions = std::move(merged);
  e.landmarks = text.landmarks;
  e.clauses = text.clauses;
  e.max_steps = max_steps;
  return e;
}

}  // namespace fsd::instructions
