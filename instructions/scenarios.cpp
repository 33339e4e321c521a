#include "instructions/scenarios.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "instructions/planner.h"
#include "instructions/writer.h"
#include "sim/move_safety.h"
#include "worlds/geometry.h"

namespace fsd::instructions {

using sim::Action;
using worlds::Vec2;
using worlds::Vec3;

struct ScenarioGenerator::Stretch {
  int street = -1;
  Vec2 from, along, normal;  // the stretch starts at `from` on the centre line
  double width = 0, length = 0;
  double roof = 0;     // the lowest neighbouring roof along it
  double ceiling = 0;  // the highest altitude a canyon flight may take
};

struct ScenarioGenerator::Thin {
  int building = -1;
  Vec2 axis;                      // the thin part's axis (the highest primitive's centre)
  std::vector<double> altitudes;  // where its cross-section is thin, 0.5 m apart
};

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kReach = 10;  // segmentClearance's reach for the least reference clearance
constexpr double kInset = 5;   // starts and goals stay this far inside the world's bounds

// Lattice altitudes, as the data set's: 1 m (on the ground) plus whole 3 m climbs.
double levelAltitude(int k) {
  return 1.0 + 3.0 * k;
}
int levelAtOrAbove(double z) {
  return static_cast<int>(std::ceil((z - 1.0) / 3.0 - 1e-9));
}
int levelAtOrBelow(double z) {
  return static_cast<int>(std::floor((z - 1.0) / 3.0 + 1e-9));
}

double pathLength(const std::vector<sim::FilePose>& poses) {
  double l = 0;
  for (std::size_t i = 1; i < poses.size(); ++i)
    l += norm(poses[i].position - poses[i - 1].position);
  return l;
}

Vec2 xy(Vec3 p) {
  return {p.x, p.y};
}
Vec3 at(Vec2 p, double z) {
  return {p.x, p.y, z};
}
Vec2 unit(double theta) {
  return {std::cos(theta), std::sin(theta)};
}
int headingToward(Vec2 d) {
  return headingOf(worlds::radToDeg(std::atan2(d.y, d.x)));
}

double topOf(const worlds::Primitive& p) {
  switch (p.kind) {
    case worlds::PrimitiveKind::Box: return p.center.z + p.half.z;
    case worlds::PrimitiveKind::Cylinder: return p.center.z + p.half_height;
    case worlds::PrimitiveKind::Sphere: return p.center.z + p.radius;
    case worlds::PrimitiveKind::Frustum: return p.center.z + p.height;
  }
  return p.center.z;
}

// The radius about `axis` of the circle holding the primitive's cross-section at altitude z;
// negative when the primitive does not reach z.
double sliceRadius(const worlds::Primitive& p, Vec2 axis, double z) {
  double r = -1;
  switch (p.kind) {
    case worlds::PrimitiveKind::Box:
      if (std::abs(z - p.center.z) <= p.half.z) r = std::hypot(p.half.x, p.half.y);
      break;
    case worlds::PrimitiveKind::Cylinder:
      if (std::abs(z - p.center.z) <= p.half_height) r = p.radius;
      break;
    case worlds::PrimitiveKind::Sphere: {
      const double dz = z - p.center.z;
      if (std::abs(dz) <= p.radius) r = std::sqrt(p.radius * p.radius - dz * dz);
      break;
    }
    case worlds::PrimitiveKind::Frustum:
      if (z >= p.center.z && z <= p.center.z + p.height) {
        const double t = (z - p.center.z) / p.height;
        if (p.round) {
          r = p.bottom_radius + t * (p.top_radius - p.bottom_radius);
        } else {
          r = std::hypot(p.bottom_half.x + t * (p.top_half.x - p.bottom_half.x),
                         p.bottom_half.y + t * (p.top_half.y - p.bottom_half.y));
        }
      }
      break;
  }
  return r < 0 ? -1 : norm(xy(p.center) - axis) + r;
}

// The shortest turn from heading a to heading b: + left (turn_left adds 30 deg).
int turnSteps(int from, int to) {
  const int d = ((to - from) % 12 + 12) % 12;
  return d <= 6 ? d : d - 12;
}

void appendTurns(PlanPose& pose, std::vector<Action>& raw, int heading) {
  const int steps = turnSteps(pose.heading, heading);
  const Action a = steps > 0 ? Action::TurnLeft : Action::TurnRight;
  for (int k = 0; k < std::abs(steps); ++k) {
    raw.push_back(a);
    pose = applyAction(pose, a);
  }
}

bool safe(const sim::Simulator& sim, Vec3 from, Vec3 to) {
  return sim::assessMove(sim, from, to, sim::SafetyMargins{}).hazard == sim::Hazard::None;
}

// What the families share: the simulator, the landmarks, the knobs, and the steps from a start
// and raw actions to a finished, checked episode.
struct Kit {
  sim::Simulator& sim;
  const Landmarks& lm;
  const ScenarioConfig& cfg;

  PlannerConfig planner(double lo, double hi) const {
    PlannerConfig p = cfg.episode.planner;
    p.min_altitude_m = lo;
    p.max_altitude_m = hi;
    p.clearance_margin_m = cfg.clearance_margin_m;
    p.max_expanded = std::min(p.max_expanded, cfg.max_expanded);
    return p;
  }

  // A start or goal: kInset inside the bounds (not on their edge), clear by `margin`.
  bool freePoint(Vec3 p, double margin) const {
    const auto& b = sim.world().bounds;
    return p.x >= b.min.x + kInset && p.x <= b.max.x - kInset && p.y >= b.min.y + kInset &&
           p.y <= b.max.y - kInset && sim.inBounds(p) && sim.clearance(p) >= margin &&
           !sim.collisionWorld().overlap(p);
  }

  // The building the goal is said to be beside: not a tree, within target_radius_m, visible
  // from the goal; salient, near and unique around the goal first. -1 when none.
  int targetNear(Vec3 goal) const {
    const auto& buildings = sim.world().buildings;
    std::vector<std::pair<double, int>> ranked;
    for (std::size_t i = 0; i < buildings.size(); ++i) {
      const auto& b = buildings[i];
      if (b.shape == worlds::Shape::Tree) continue;
      const double cut = cfg.target_radius_m + 0.5 * std::hypot(b.size.x, b.size.y);
      if (std::hypot(b.center.x - goal.x, b.center.y - goal.y) > cut) continue;
      const int bi = static_cast<int>(i);
      const double d = lm.distanceTo(bi, goal);
      if (d > cfg.target_radius_m) continue;
      const double score = lm.salience(bi) - d / 10 + (lm.uniqueNear(bi, goal) ? 3 : 0);
      ranked.push_back({-score, bi});
    }
    std::sort(ranked.begin(), ranked.end());
    for (const auto& r : ranked) {
      if (lm.visible(goal, r.second)) return r.second;
    }
    return -1;
  }

  // Away from the nearest surface until the clearance is at least `margin`: per move the
  // heading whose forward_3 ends clearest (a turn costing 0.25 m of it) among the moves
  // assessMove passes, the turns first. False when it takes more than escape_moves.
  bool escape(PlanPose& pose, std::vector<Action>& raw, double margin) const {
    for (int k = 0; k < cfg.escape_moves && sim.clearance(pose.position) < margin; ++k) {
      int best = -1;
      double best_score = -kInf;
      for (int h = 0; h < 12; ++h) {
        const PlanPose q = applyAction({pose.position, h}, Action::Forward3);
        if (!sim.inBounds(q.position) || !safe(sim, pose.position, q.position)) continue;
        const double score =
            sim.clearance(q.position) - 0.25 * std::abs(turnSteps(pose.heading, h));
        if (score > best_score) {
          best = h;
          best_score = score;
        }
      }
      if (best < 0) return false;
      appendTurns(pose, raw, best);
      raw.push_back(Action::Forward3);
      pose = applyAction(pose, Action::Forward3);
    }
    return sim.clearance(pose.position) >= margin;
  }

  // Straight up to the first altitude at or above `z`, every climb clear by `margin`.
  bool climbTo(PlanPose& pose, std::vector<Action>& raw, double z, double margin) const {
    while (pose.position.z < z - 1e-9) {
      const PlanPose q = applyAction(pose, Action::Ascend);
      if (!sim.inBounds(q.position) || sim.clearance(q.position) < margin ||
          !safe(sim, pose.position, q.position)) {
        return false;
      }
      raw.push_back(Action::Ascend);
      pose = q;
    }
    return true;
  }

  using Property = std::function<bool(const std::vector<sim::FilePose>&, double min_clearance)>;

  // Merges the raw actions, replays them, checks every move with assessMove and the family's
  // property, then writes the instruction. The goal is the reference's end unless `goal` is set.
  std::optional<sim::Episode> finish(const sim::FilePose& start, const std::vector<Action>& raw,
                                     int target, bool ground, Rng& rng, ScenarioCounters& c,
                                     ScenarioInfo& info, const Property& property,
                                     std::optional<sim::Goal> goal = std::nullopt,
                                     std::optional<int> max_steps = std::nullopt) const {
    const int limit = max_steps.value_or(cfg.episode.max_steps);
    std::vector<Action> merged = mergeForwards(raw);
    merged.push_back(Action::Stop);
    if (static_cast<int>(merged.size()) > limit ||
        static_cast<int>(merged.size()) < cfg.min_actions) {
      ++c.bad_length;
      return std::nullopt;
    }
    auto poses = replayActions(sim, start, merged);
    if (!poses) {
      ++c.replay;
      return std::nullopt;
    }
    double least = kInf;
    for (std::size_t i = 1; i < poses->size(); ++i) {
      const Vec3 a = (*poses)[i - 1].position, b = (*poses)[i].position;
      if (a.x == b.x && a.y == b.y && a.z == b.z) continue;
      if (!safe(sim, a, b)) {
        ++c.unsafe;
        return std::nullopt;
      }
      least = std::min(least, sim.clearanceIndex().segmentClearance(a, b, kReach));
    }
    const double length = pathLength(*poses);
    if (length < cfg.min_path_m) {
      ++c.bad_length;
      return std::nullopt;
    }
    if (goal && norm(poses->back().position - goal->position) > goal->radius_m) {
      ++c.no_path;
      return std::nullopt;
    }
    if (property && !property(*poses, least)) {
      ++c.property;
      return std::nullopt;
    }
    info.start_clearance_m = sim.clearance(start.position);
    info.min_clearance_m = least;

    const sim::Goal end =
        goal ? *goal : sim::Goal{poses->back().position, cfg.episode.goal_radius_m};
    return episodeFromReference(lm, start, std::move(merged), std::move(*poses), ground, target,
                                end, limit, rng);
  }

  // Plans from `from` (after `raw`) to `goal` and finishes the episode.
  std::optional<sim::Episode> planAndFinish(const sim::FilePose& start, PlanPose from,
                                            std::vector<Action> raw, Vec3 goal,
                                            const PlannerConfig& pc, int target, Rng& rng,
                                            ScenarioCounters& c, ScenarioInfo& info,
                                            const Property& property) const {
    const Planner planner(sim, pc);
    const auto plan = planner.plan(from, goal);
    if (!plan) {
      ++c.no_path;
      return std::nullopt;
    }
    c.expanded += plan->expanded;
    raw.insert(raw.end(), plan->actions.begin(), plan->actions.end());
    return finish(start, raw, target, false, rng, c, info, property);
  }
};

std::optional<sim::Episode> perturbWith(const Kit& kit, const sim::Episode& episode,
                                        std::uint64_t seed, ScenarioCounters& c,
                                        ScenarioInfo& info) {
  const ScenarioConfig& cfg = kit.cfg;
  sim::Simulator& sim = kit.sim;
  Rng rng(seed);
  info.family = Family::Perturbed;
  const Vec3 s = episode.start.position;
  int prim = -1;
  const double c0 = sim.clearanceIndex().nearest(s, &prim);
  info.base_start_clearance_m = c0;
  const double hi = std::min(cfg.perturb_max_clearance_m, c0 - cfg.perturb_min_gain_m);
  if (prim < 0 || !std::isfinite(c0) || hi < cfg.perturb_min_clearance_m) {
    ++c.no_site;
    return std::nullopt;
  }
  const double want = rng.uniform(cfg.perturb_min_clearance_m, hi);
  // Towards the nearest surface point: down the gradient of the distance to that primitive.
  const worlds::Primitive& p = sim.primitives()[static_cast<std::size_t>(prim)];
  const double h = 1e-3;
  const Vec3 grad{worlds::distance(p, s + Vec3{h, 0, 0}) - worlds::distance(p, s - Vec3{h, 0, 0}),
                  worlds::distance(p, s + Vec3{0, h, 0}) - worlds::distance(p, s - Vec3{0, h, 0}),
                  worlds::distance(p, s + Vec3{0, 0, h}) - worlds::distance(p, s - Vec3{0, 0, h})};
  if (norm(grad) < 1e-9) {
    ++c.no_site;
    return std::nullopt;
  }
  const Vec3 d = -1.0 * normalized(grad);
  double lo_t = 0, hi_t = c0;  // clearance(s + t d) - want: > 0 at lo_t, <= 0 at hi_t
  for (int k = 0; k < 40; ++k) {
    const double mid = 0.5 * (lo_t + hi_t);
    (sim.clearance(s + mid * d) > want ? lo_t : hi_t) = mid;
  }
  const Vec3 start = s + lo_t * d;
  const double sc = sim.clearance(start);
  if (start.z < std::min(s.z, sim::SafetyMargins{}.min_altitude_m) - 1e-9 || !sim.inBounds(start) ||
      sim.collisionWorld().overlap(start) || sc < cfg.perturb_min_clearance_m - 1e-6 ||
      sc > hi + 1e-6 || sc >= c0) {
    ++c.no_site;
    return std::nullopt;
  }
  info.building = p.building;

  const int heading = headingOf(episode.start.yaw_deg);
  const sim::FilePose start_pose{start, headingYawDeg(heading)};
  const PlannerConfig& pc = cfg.episode.planner;
  PlanPose from{start, heading};
  std::vector<Action> raw;
  const bool ground = start.z <= cfg.episode.ground_altitude_m + 0.5;
  if (!kit.escape(from, raw, pc.clearance_margin_m) ||
      !kit.climbTo(from, raw, pc.min_altitude_m, pc.clearance_margin_m)) {
    ++c.no_path;
    return std::nullopt;
  }
  const auto plan = Planner(sim, pc).plan(from, episode.goal.position);
  if (!plan) {
    ++c.no_path;
    return std::nullopt;
  }
  c.expanded += plan->expanded;
  raw.insert(raw.end(), plan->actions.begin(), plan->actions.end());

  int target = -1;
  if (!episode.landmarks.empty()) {
    const auto& buildings = sim.world().buildings;
    for (std::size_t i = 0; i < buildings.size(); ++i) {
      if (buildings[i].id == episode.landmarks.back()) target = static_cast<int>(i);
    }
  }
  if (target < 0) target = kit.targetNear(episode.goal.position);
  if (target < 0) {
    ++c.no_target;
    return std::nullopt;
  }
  auto e = kit.finish(start_pose, raw, target, ground, rng, c, info, nullptr, episode.goal,
                      episode.max_steps);
  if (!e) return std::nullopt;
  e->episode_id = episode.episode_id;
  e->world = episode.world;
  e->world_path = episode.world_path;
  e->split = episode.split;
  e->extras = episode.extras;
  return e;
}

constexpr std::uint64_t kFamilySalt = 0x5CE7A410;

}  // namespace

const char* toString(Family f) {
  switch (f) {
    case Family::Canyon: return "canyon";
    case Family::Graze: return "graze";
    case Family::Thin: return "thin";
    case Family::Occluded: return "occluded";
    case Family::WallStart: return "wall_start";
    case Family::Perturbed: return "perturbed";
  }
  return "";
}

std::optional<Family> parseFamily(const std::string& word) {
  for (Family f : allFamilies()) {
    if (word == toString(f)) return f;
  }
  return std::nullopt;
}

std::vector<Family> allFamilies() {
  return {Family::Canyon,   Family::Graze,     Family::Thin,
          Family::Occluded, Family::WallStart, Family::Perturbed};
}

ScenarioGenerator::~ScenarioGenerator() = default;

ScenarioGenerator::ScenarioGenerator(sim::Simulator& sim, ScenarioConfig config)
    : sim_(sim),
      config_(config),
      landmarks_(sim, config.episode.landmarks),
      builder_(sim, config.episode) {
  const auto& world = sim.world();
  const auto& buildings = world.buildings;
  const auto& prims = sim.primitives();
  parts_.resize(buildings.size());
  for (std::size_t i = 0; i < prims.size(); ++i) {
    const int b = prims[i].building;
    if (b >= 0 && static_cast<std::size_t>(b) < parts_.size())
      parts_[static_cast<std::size_t>(b)].push_back(static_cast<int>(i));
  }
  const ScenarioConfig& cfg = config_;
  const double band_hi = cfg.episode.planner.max_altitude_m;

  for (std::size_t i = 0; i < buildings.size(); ++i) {
    const auto& b = buildings[i];
    const int bi = static_cast<int>(i);
    const bool tree = b.shape == worlds::Shape::Tree;
    const double small = std::min(b.size.x, b.size.y);
    if (!tree && b.height >= 8) targets_.push_back(bi);
    if (!tree && small >= 6 && b.height >= cfg.graze_min_roof_m &&
        b.height + cfg.graze_roof_gap_max_m <= cfg.graze_max_roof_m &&
        b.roof != worlds::Roof::Spire &&
        (b.shape == worlds::Shape::Box || b.shape == worlds::Shape::Cylinder ||
         b.shape == worlds::Shape::Tiered || b.shape == worlds::Shape::LShape)) {
      roofs_.push_back(bi);
    }
    if (!tree && b.height >= cfg.low_altitude_m + 4) {
      sides_.push_back(bi);
      walls_.push_back(bi);
    }
    if (!tree && small >= 6 && b.height >= cfg.occluded_min_height_m) occluders_.push_back(bi);

    // Thin: the highest primitive's axis, and the altitudes where everything of the building at
    // that altitude lies within thin_max_radius_m of it.
    const auto& part = parts_[i];
    if (part.empty()) continue;
    int top = part.front();
    for (int k : part) {
      if (topOf(prims[static_cast<std::size_t>(k)]) > topOf(prims[static_cast<std::size_t>(top)]))
        top = k;
    }
    Thin t;
    t.building = bi;
    t.axis = xy(prims[static_cast<std::size_t>(top)].center);
    const double z_hi = std::min(b.height - cfg.thin_below_top_m, cfg.thin_max_altitude_m);
    for (double z = std::ceil(2 * cfg.thin_min_altitude_m) / 2; z <= z_hi + 1e-9; z += 0.5) {
      double r = -1;
      for (int k : part)
        r = std::max(r, sliceRadius(prims[static_cast<std::size_t>(k)], t.axis, z));
      if (r >= 0 && r <= cfg.thin_max_radius_m) t.altitudes.push_back(z);
    }
    if (!t.altitudes.empty()) thins_.push_back(std::move(t));
  }

  // Canyon stretches: samples 3 m apart along every street, each with a building (not a tree)
  // on both sides within canyon_side_gap_m of the street's edge, at least canyon_min_roof_m tall.
  const double step = 3;
  std::vector<std::pair<double, Stretch>> ranked;
  for (std::size_t si = 0; si < world.streets.size(); ++si) {
    const auto& st = world.streets[si];
    const Vec2 d = st.to - st.from;
    const double len = norm(d);
    if (len < cfg.canyon_min_length_m) continue;
    const Vec2 a = (1.0 / len) * d, n{-a.y, a.x};
    const int samples = static_cast<int>(std::floor(len / step)) + 1;
    std::vector<double> roof(static_cast<std::size_t>(samples), -1);
    for (int k = 0; k < samples; ++k) {
      const Vec2 s = st.from + (k * step) * a;
      double side_roof[2] = {-1, -1};
      for (int side = 0; side < 2; ++side) {
        const double sign = side == 0 ? 1 : -1;
        const Vec2 q = s + (sign * 0.5 * st.width) * n;
        int pi = -1;
        const double dist = sim.clearanceIndex().nearest(at(q, 2), &pi);
        if (pi < 0 || dist > cfg.canyon_side_gap_m) continue;
        const worlds::Primitive& p = prims[static_cast<std::size_t>(pi)];
        const auto& b = buildings[static_cast<std::size_t>(p.building)];
        if (b.shape == worlds::Shape::Tree || dot(xy(p.center) - s, sign * n) <= 0) continue;
        side_roof[side] = b.height;
      }
      const double r = std::min(side_roof[0], side_roof[1]);
      if (r >= cfg.canyon_min_roof_m) roof[static_cast<std::size_t>(k)] = r;
    }
    // Runs of canyon samples, cut into pieces of at most canyon_max_length_m.
    const int max_run = std::max(2, static_cast<int>(cfg.canyon_max_length_m / step));
    int k = 0;
    while (k < samples) {
      if (roof[static_cast<std::size_t>(k)] < 0) {
        ++k;
        continue;
      }
      int e = k;
      while (e + 1 < samples && e - k + 1 < max_run + 1 &&
             roof[static_cast<std::size_t>(e + 1)] >= 0)
        ++e;
      Stretch sr;
      sr.street = static_cast<int>(si);
      sr.from = st.from + (k * step) * a;
      sr.along = a;
      sr.normal = n;
      sr.width = st.width;
      sr.length = (e - k) * step;
      sr.roof = kInf;
      for (int j = k; j <= e; ++j) sr.roof = std::min(sr.roof, roof[static_cast<std::size_t>(j)]);
      sr.ceiling =
          std::min({cfg.canyon_roof_fraction * sr.roof, sr.roof - cfg.canyon_roof_gap_m, band_hi});
      if (sr.length >= cfg.canyon_min_length_m &&
          levelAtOrAbove(cfg.low_altitude_m) <= levelAtOrBelow(sr.ceiling)) {
        ranked.push_back({-sr.roof / sr.width, sr});
      }
      k = e + 1;
    }
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  const std::size_t keep = std::max<std::size_t>(
      1, static_cast<std::size_t>(
             std::ceil(cfg.canyon_top_fraction * static_cast<double>(ranked.size()))));
  for (std::size_t i = 0; i < ranked.size() && i < keep; ++i)
    stretches_.push_back(ranked[i].second);
}

int ScenarioGenerator::siteCount(Family family) const {
  switch (family) {
    case Family::Canyon: return static_cast<int>(stretches_.size());
    case Family::Graze: return static_cast<int>(roofs_.size() + sides_.size());
    case Family::Thin: return static_cast<int>(thins_.size());
    case Family::Occluded: return static_cast<int>(occluders_.size());
    case Family::WallStart: return static_cast<int>(walls_.size());
    case Family::Perturbed: return static_cast<int>(targets_.size());
  }
  return 0;
}

std::optional<sim::Episode> ScenarioGenerator::build(Family family, std::uint64_t seed,
                                                     ScenarioCounters* counters,
                                                     ScenarioInfo* info) {
  ScenarioCounters local;
  ScenarioCounters& c = counters ? *counters : local;
  ScenarioInfo local_info;
  ScenarioInfo& in = info ? *info : local_info;
  if (!available(family)) return std::nullopt;
  const Kit kit{sim_, landmarks_, config_};
  Rng rng(mixSeed(seed, kFamilySalt + static_cast<std::uint64_t>(family)));
  for (int attempt = 0; attempt < config_.attempts; ++attempt) {
    ++c.attempts;
    in = ScenarioInfo();
    in.family = family;
    std::optional<sim::Episode> e;
    switch (family) {
      case Family::Canyon: e = canyon(rng, c, in); break;
      case Family::Graze: e = graze(rng, c, in); break;
      case Family::Thin: e = thin(rng, c, in); break;
      case Family::Occluded: e = occluded(rng, c, in); break;
      case Family::WallStart: e = wallStart(rng, c, in); break;
      case Family::Perturbed: {
        const std::uint64_t base_seed = mixSeed(seed, static_cast<std::uint64_t>(attempt));
        const auto base = builder_.build(base_seed);
        if (!base) {
          ++c.no_base;
          break;
        }
        e = perturbWith(kit, *base, rng.next(), c, in);
        in.base_seed = base_seed;
        break;
      }
    }
    if (e) return e;
  }
  return std::nullopt;
}

std::optional<sim::Episode> ScenarioGenerator::canyon(Rng& rng, ScenarioCounters& c,
                                                      ScenarioInfo& info) {
  const Kit kit{sim_, landmarks_, config_};
  const ScenarioConfig& cfg = config_;
  const Stretch& st = rng.pick(stretches_);
  const double len =
      rng.uniform(cfg.canyon_min_length_m, std::min(cfg.canyon_max_length_m, st.length));
  const double t0 = rng.uniform(0, st.length - len);
  const bool forward = rng.chance(0.5);
  const double ta = forward ? t0 : t0 + len, tb = forward ? t0 + len : t0;
  const int lo = levelAtOrAbove(cfg.low_altitude_m), hi = levelAtOrBelow(st.ceiling);
  // Off the centre line towards one side, both ends alike.
  const Vec2 side = (rng.uniform(-1, 1) * cfg.canyon_lateral_fraction * 0.5 * st.width) * st.normal;
  const Vec3 start = at(st.from + ta * st.along + side, levelAltitude(rng.integer(lo, hi)));
  const Vec3 goal = at(st.from + tb * st.along + side, levelAltitude(rng.integer(lo, hi)));
  info.street = st.street;
  info.roof_m = st.roof;
  const PlannerConfig pc = kit.planner(levelAltitude(lo), st.ceiling);
  if (!kit.freePoint(start, pc.clearance_margin_m) || !kit.freePoint(goal, pc.clearance_margin_m)) {
    ++c.no_site;
    return std::nullopt;
  }
  const int target = kit.targetNear(goal);
  if (target < 0) {
    ++c.no_target;
    return std::nullopt;
  }
  const int heading = headingToward(forward ? st.along : -1.0 * st.along);
  const double half = 0.5 * st.width + cfg.canyon_corridor_slack_m;
  auto inside = [&](const std::vector<sim::FilePose>& poses, double) {
    for (const auto& p : poses) {
      const Vec2 r = xy(p.position) - st.from;
      const double along = dot(r, st.along);
      if (std::abs(dot(r, st.normal)) > half || along < -half || along > st.length + half ||
          p.position.z > st.ceiling + 1e-9) {
        return false;
      }
    }
    return true;
  };
  return kit.planAndFinish({start, headingYawDeg(heading)}, {start, heading}, {}, goal, pc, target,
                           rng, c, info, inside);
}

std::optional<sim::Episode> ScenarioGenerator::graze(Rng& rng, ScenarioCounters& c,
                                                     ScenarioInfo& info) {
  const Kit kit{sim_, landmarks_, config_};
  const ScenarioConfig& cfg = config_;
  const auto& buildings = sim_.world().buildings;
  const auto& prims = sim_.primitives();
  const bool over = !roofs_.empty() && (sides_.empty() || rng.chance(cfg.graze_roof_fraction));
  const int bi = rng.pick(over ? roofs_ : sides_);
  const auto& b = buildings[static_cast<std::size_t>(bi)];
  const double reach = 0.5 * std::hypot(b.size.x, b.size.y);
  const double theta = rng.uniform(0, 2 * worlds::kPi);
  const Vec2 a = unit(theta), n{-a.y, a.x};
  info.building = bi;
  Vec2 through;
  double z = 0;
  PlannerConfig pc;
  if (over) {
    // Over the highest primitive's centre, at roof + gap, level all the way.
    int top = parts_[static_cast<std::size_t>(bi)].front();
    for (int k : parts_[static_cast<std::size_t>(bi)]) {
      if (topOf(prims[static_cast<std::size_t>(k)]) > topOf(prims[static_cast<std::size_t>(top)]))
        top = k;
    }
    z = b.height + rng.uniform(cfg.graze_roof_gap_min_m, cfg.graze_roof_gap_max_m);
    through = xy(prims[static_cast<std::size_t>(top)].center);
    pc = kit.planner(z, z);
    info.roof_m = b.height;
  } else {
    // Past a side: the straight line at a lattice altitude below the roof, offset from the
    // tangent to the building's cross-section by -graze_clip_m..+1 m (clipping it or just
    // missing it).
    const int lo = levelAtOrAbove(cfg.low_altitude_m);
    const int hi = levelAtOrBelow(std::min(0.8 * b.height, cfg.episode.planner.max_altitude_m));
    z = levelAltitude(rng.integer(lo, std::max(lo, hi)));
    const Vec2 centre = b.center;
    auto lineGap = [&](double off) {
      double g = kInf;
      for (double t = -reach - 2; t <= reach + 2; t += 0.5)
        g = std::min(g, landmarks_.distanceTo(bi, at(centre + off * n + t * a, z)));
      return g;
    };
    double in = 0, out = reach + 1;
    if (lineGap(in) > 0) {
      ++c.no_site;
      return std::nullopt;
    }
    for (int k = 0; k < 12; ++k) {
      const double mid = 0.5 * (in + out);
      (lineGap(mid) > 0 ? out : in) = mid;
    }
    const double sign = rng.chance(0.5) ? 1 : -1;
    through = centre + (sign * (out + rng.uniform(-cfg.graze_clip_m, 1.0))) * n;
    pc = kit.planner(levelAltitude(lo), cfg.episode.planner.max_altitude_m);
  }
  const Vec3 start =
      at(through - (reach + rng.uniform(cfg.graze_leg_min_m, cfg.graze_leg_max_m)) * a, z);
  const Vec3 goal =
      at(through + (reach + rng.uniform(cfg.graze_leg_min_m, cfg.graze_leg_max_m)) * a, z);
  if (!kit.freePoint(start, pc.clearance_margin_m) || !kit.freePoint(goal, pc.clearance_margin_m)) {
    ++c.no_site;
    return std::nullopt;
  }
  const int target = kit.targetNear(goal);
  if (target < 0) {
    ++c.no_target;
    return std::nullopt;
  }
  const double max_clearance = cfg.graze_max_clearance_m;
  auto grazes = [max_clearance](const std::vector<sim::FilePose>&, double least) {
    return least <= max_clearance;
  };
  const int heading = headingOf(worlds::radToDeg(theta));
  return kit.planAndFinish({start, headingYawDeg(heading)}, {start, heading}, {}, goal, pc, target,
                           rng, c, info, grazes);
}

std::optional<sim::Episode> ScenarioGenerator::thin(Rng& rng, ScenarioCounters& c,
                                                    ScenarioInfo& info) {
  const Kit kit{sim_, landmarks_, config_};
  const ScenarioConfig& cfg = config_;
  const Thin& t = rng.pick(thins_);
  const double z = rng.pick(t.altitudes);
  info.building = t.building;
  const PlannerConfig pc = kit.planner(std::min(z, std::max(2.5, z - 3)), z + 6);
  auto lineGap = [&](Vec3 s, Vec3 g) {
    double least = kInf;
    const double len = norm(g - s);
    for (double u = 0; u <= len; u += 0.25)
      least = std::min(least, landmarks_.distanceTo(t.building, s + (u / len) * (g - s)));
    return least;
  };
  for (int tries = 0; tries < 6; ++tries) {
    const double theta = rng.uniform(0, 2 * worlds::kPi);
    const Vec2 a = unit(theta), n{-a.y, a.x};
    const double off = rng.uniform(-1, 1) * (cfg.thin_max_radius_m + cfg.thin_near_m);
    const Vec2 through = t.axis + off * n;
    const Vec3 start = at(through - rng.uniform(cfg.thin_leg_min_m, cfg.thin_leg_max_m) * a, z);
    const Vec3 goal = at(through + rng.uniform(cfg.thin_leg_min_m, cfg.thin_leg_max_m) * a, z);
    if (lineGap(start, goal) > cfg.thin_near_m) continue;
    if (!kit.freePoint(start, pc.clearance_margin_m) ||
        !kit.freePoint(goal, pc.clearance_margin_m)) {
      continue;
    }
    const int target = kit.targetNear(goal);
    if (target < 0) {
      ++c.no_target;
      return std::nullopt;
    }
    const int heading = headingOf(worlds::radToDeg(theta));
    return kit.planAndFinish({start, headingYawDeg(heading)}, {start, heading}, {}, goal, pc,
                             target, rng, c, info, nullptr);
  }
  ++c.no_site;
  return std::nullopt;
}

std::optional<sim::Episode> ScenarioGenerator::occluded(Rng& rng, ScenarioCounters& c,
                                                        ScenarioInfo& info) {
  const Kit kit{sim_, landmarks_, config_};
  const ScenarioConfig& cfg = config_;
  const int bi = rng.pick(occluders_);
  const auto& b = sim_.world().buildings[static_cast<std::size_t>(bi)];
  info.building = bi;
  const double reach = 0.5 * std::hypot(b.size.x, b.size.y);
  const double band_hi = cfg.episode.planner.max_altitude_m;
  const int lo = levelAtOrAbove(cfg.episode.planner.min_altitude_m);
  const int hi = levelAtOrBelow(std::min(0.8 * b.height, band_hi));
  if (hi < lo) {
    ++c.no_site;
    return std::nullopt;
  }
  const PlannerConfig pc = kit.planner(cfg.episode.planner.min_altitude_m, band_hi);
  const double theta = rng.uniform(0, 2 * worlds::kPi);
  const double z = levelAltitude(rng.integer(lo, hi));
  const Vec3 goal =
      at(b.center + (reach + rng.uniform(cfg.episode.goal_min_gap_m, cfg.episode.goal_max_gap_m)) *
                        unit(theta),
         z);
  const double gap = landmarks_.distanceTo(bi, goal);
  if (gap < cfg.episode.goal_min_gap_m || gap > cfg.episode.goal_max_gap_m + 5 ||
      !kit.freePoint(goal, pc.clearance_margin_m) || !landmarks_.visible(goal, bi) ||
      !landmarks_.uniqueNear(bi, goal)) {
    ++c.no_site;
    return std::nullopt;
  }
  const double back = theta + worlds::kPi + rng.uniform(-0.35, 0.35);
  const Vec3 start = at(
      b.center + (reach + rng.uniform(cfg.occluded_far_min_m, cfg.occluded_far_max_m)) * unit(back),
      levelAltitude(rng.integer(lo, hi)));
  if (!kit.freePoint(start, pc.clearance_margin_m)) {
    ++c.no_site;
    return std::nullopt;
  }
  if (sim_.checkMove(start, goal).free) {
    ++c.property;
    return std::nullopt;
  }
  const int heading = headingToward(xy(goal) - xy(start));
  return kit.planAndFinish({start, headingYawDeg(heading)}, {start, heading}, {}, goal, pc, bi, rng,
                           c, info, nullptr);
}

std::optional<sim::Episode> ScenarioGenerator::wallStart(Rng& rng, ScenarioCounters& c,
                                                         ScenarioInfo& info) {
  const Kit kit{sim_, landmarks_, config_};
  const ScenarioConfig& cfg = config_;
  const auto& buildings = sim_.world().buildings;
  const auto& prims = sim_.primitives();
  const int bi = rng.pick(walls_);
  const auto& b = buildings[static_cast<std::size_t>(bi)];
  info.building = bi;
  const double band_hi = cfg.episode.planner.max_altitude_m;
  const int lo = levelAtOrAbove(cfg.low_altitude_m);
  const int hi = levelAtOrBelow(std::min(0.8 * b.height, band_hi));
  const double z = levelAltitude(rng.integer(lo, std::max(lo, hi)));
  const double want = rng.uniform(cfg.wall_min_clearance_m, cfg.wall_max_clearance_m);
  const double theta = rng.uniform(0, 2 * worlds::kPi);
  const bool facing = rng.chance(cfg.wall_facing_fraction);
  const bool left = rng.chance(0.5);
  // From inside a primitive of the building that reaches z, outwards to `want` from it.
  std::vector<int> body;
  for (int k : parts_[static_cast<std::size_t>(bi)]) {
    if (sliceRadius(prims[static_cast<std::size_t>(k)], b.center, z) >= 0) body.push_back(k);
  }
  if (body.empty()) {
    ++c.no_site;
    return std::nullopt;
  }
  const Vec2 origin = xy(prims[static_cast<std::size_t>(rng.pick(body))].center);
  const Vec2 dir = unit(theta);
  auto gapAt = [&](double r) { return landmarks_.distanceTo(bi, at(origin + r * dir, z)); };
  double r_in = 0, r_out = 0;
  const double r_max = std::hypot(b.size.x, b.size.y) + cfg.wall_max_clearance_m + 1;
  while (r_out <= r_max && gapAt(r_out) < want) r_out += 0.5;
  if (r_out > r_max || gapAt(0) >= want) {
    ++c.no_site;
    return std::nullopt;
  }
  r_in = std::max(0.0, r_out - 0.5);
  for (int k = 0; k < 30; ++k) {
    const double mid = 0.5 * (r_in + r_out);
    (gapAt(mid) < want ? r_in : r_out) = mid;
  }
  const Vec3 start = at(origin + r_out * dir, z);
  const double sc = sim_.clearance(start);
  if (sc < cfg.wall_min_clearance_m || sc > cfg.wall_max_clearance_m || !sim_.inBounds(start) ||
      sim_.collisionWorld().overlap(start)) {
    ++c.no_site;
    return std::nullopt;
  }
  // Towards the wall: down the clearance's horizontal gradient.
  const double h = 1e-3;
  const Vec2 grad{sim_.clearance(start + Vec3{h, 0, 0}) - sim_.clearance(start - Vec3{h, 0, 0}),
                  sim_.clearance(start + Vec3{0, h, 0}) - sim_.clearance(start - Vec3{0, h, 0})};
  if (norm(grad) < 1e-9) {
    ++c.no_site;
    return std::nullopt;
  }
  int heading = headingToward(-1.0 * grad);
  if (!facing) heading = (heading + (left ? 3 : 9)) % 12;
  const sim::FilePose start_pose{start, headingYawDeg(heading)};

  // A goal beside another building, 40-115 m away (the data set's range), as the data set's.
  const EpisodeConfig& ec = cfg.episode;
  std::vector<int> near;
  for (int ti : targets_) {
    const auto& tb = buildings[static_cast<std::size_t>(ti)];
    const double d = std::hypot(tb.center.x - start.x, tb.center.y - start.y);
    const double reach = 0.5 * std::hypot(tb.size.x, tb.size.y);
    if (d >= ec.min_start_goal_m - reach - ec.goal_max_gap_m &&
        d <= ec.max_start_goal_m + reach + ec.goal_max_gap_m)
      near.push_back(ti);
  }
  if (near.empty()) {
    ++c.no_target;
    return std::nullopt;
  }
  const PlannerConfig pc = kit.planner(levelAltitude(lo), band_hi);
  int target = -1;
  Vec3 goal;
  for (int g = 0; g < 12 && target < 0; ++g) {
    const int ti = rng.pick(near);
    const auto& tb = buildings[static_cast<std::size_t>(ti)];
    const double reach = 0.5 * std::hypot(tb.size.x, tb.size.y);
    const int top =
        std::max(lo, std::min(levelAtOrBelow(band_hi), levelAtOrBelow(0.8 * tb.height)));
    const double gt = rng.uniform(0, 2 * worlds::kPi);
    goal = at(tb.center + (reach + rng.uniform(ec.goal_min_gap_m, ec.goal_max_gap_m)) * unit(gt),
              levelAltitude(rng.integer(lo, top)));
    const double dist = std::hypot(goal.x - start.x, goal.y - start.y);
    const double gap = landmarks_.distanceTo(ti, goal);
    if (dist >= ec.min_start_goal_m && dist <= ec.max_start_goal_m && gap >= ec.goal_min_gap_m &&
        gap <= ec.goal_max_gap_m + 5 && kit.freePoint(goal, pc.clearance_margin_m) &&
        landmarks_.visible(goal, ti) && landmarks_.uniqueNear(ti, goal)) {
      target = ti;
    }
  }
  if (target < 0) {
    ++c.no_target;
    return std::nullopt;
  }
  PlanPose from{start, heading};
  std::vector<Action> raw;
  if (!kit.escape(from, raw, pc.clearance_margin_m)) {
    ++c.no_path;
    return std::nullopt;
  }
  return kit.planAndFinish(start_pose, from, raw, goal, pc, target, rng, c, info, nullptr);
}

std::optional<sim::Episode> perturbEpisode(sim::Simulator& sim, const sim::Episode& episode,
                                           std::uint64_t seed, const ScenarioConfig& config,
                                           ScenarioInfo* info) {
  const Landmarks landmarks(sim, config.episode.landmarks);
  const Kit kit{sim, landmarks, config};
  ScenarioCounters c;
  ScenarioInfo local;
  return perturbWith(kit, episode, mixSeed(seed, kFamilySalt + kFamilyCount), c,
                     info ? *info : local);
}

}  // namespace fsd::instructions
