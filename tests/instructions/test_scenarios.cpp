#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "core/random.h"
#include "instructions/episode_builder.h"
#include "instructions/planner.h"
#include "instructions/scenarios.h"
#include "sim/move_safety.h"
#include "test_world_fixtures.h"
#include "worlds/geometry.h"
#include "worlds/world_json.h"

using namespace fsd;
using fsd::instructions::Family;
using fsd::sim::Action;
using worlds::Vec2;
using worlds::Vec3;

namespace {

// One example world with its simulator and generator, built once per test run.
struct Place {
  sim::Simulator sim;
  instructions::ScenarioGenerator gen;
  explicit Place(const std::string& name)
      : sim(worlds::loadWorld(test::exampleWorld(name))), gen(sim) {}
};

Place& place(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Place>> places;
  auto& p = places[name];
  if (!p) p = std::make_unique<Place>(name);
  return *p;
}

Vec2 xy(Vec3 p) {
  return {p.x, p.y};
}

// Distance from p to building `b` (0 inside), over its primitives.
double distanceTo(const sim::Simulator& sim, int b, Vec3 p) {
  static const sim::Simulator* cached = nullptr;
  static std::vector<std::vector<worlds::Primitive>> parts;
  if (cached != &sim) {
    parts.assign(sim.world().buildings.size(), {});
    for (const auto& q : sim.primitives()) parts[static_cast<std::size_t>(q.building)].push_back(q);
    cached = &sim;
  }
  double d = INFINITY;
  for (const auto& q : parts[static_cast<std::size_t>(b)]) d = std::min(d, worlds::distance(q, p));
  return d;
}

// What every scenario episode must be, whatever its family: complete, its reference replaying
// through the simulator without collision to within the goal radius, every move passing the
// shield's rule (assessMove with the default margins), and a round trip through the episode
// file format.
void checkEpisode(sim::Simulator& sim, sim::Episode e) {
  INFO(sim::episodeToJson(e));
  REQUIRE_FALSE(e.instruction.empty());
  REQUIRE_FALSE(e.reference_actions.empty());
  REQUIRE(e.reference_actions.back() == Action::Stop);
  REQUIRE(e.reference_path.size() == e.reference_actions.size());  // start + all but stop
  CHECK(std::count(e.reference_actions.begin(), e.reference_actions.end(), Action::Stop) == 1);
  CHECK(static_cast<int>(e.reference_actions.size()) <= e.max_steps);
  CHECK(e.goal.radius_m == sim::kDefaultGoalRadius);
  CHECK_FALSE(e.landmarks.empty());
  for (const auto& id : e.landmarks) CHECK(sim.world().find(id));
  // Clauses cover every action once, in order.
  REQUIRE_FALSE(e.clauses.empty());
  int next = 0;
  for (const auto& c : e.clauses) {
    CHECK(c.first == next);
    CHECK(c.last >= c.first);
    next = c.last + 1;
  }
  CHECK(next == static_cast<int>(e.reference_actions.size()));
  // Forwards are merged: never two forward_3, nor a forward_3 or forward_6 before another forward.
  for (std::size_t i = 1; i < e.reference_actions.size(); ++i) {
    const Action a = e.reference_actions[i - 1], b = e.reference_actions[i];
    const bool fwd_b = b == Action::Forward3 || b == Action::Forward6 || b == Action::Forward9;
    CHECK_FALSE(((a == Action::Forward3 || a == Action::Forward6) && fwd_b));
  }
  CHECK(norm(e.start.position - e.reference_path.front().position) == 0);
  CHECK(e.start.yaw_deg == e.reference_path.front().yaw_deg);

  for (std::size_t i = 1; i < e.reference_path.size(); ++i) {
    const auto a = sim::assessMove(sim, e.reference_path[i - 1].position,
                                   e.reference_path[i].position, sim::SafetyMargins{});
    INFO("move " << i << ": " << (a.hazard == sim::Hazard::None ? "none" : toString(a.hazard))
                 << ", least clearance " << a.min_clearance_m << ", at the start "
                 << a.start_clearance_m);
    CHECK(a.hazard == sim::Hazard::None);
  }

  sim.reset(e);
  REQUIRE_FALSE(sim.done());
  std::size_t k = 0;
  for (Action a : e.reference_actions) {
    const sim::StepRecord& r = sim.step(a);
    CHECK_FALSE(r.collided);
    if (a == Action::Stop) break;
    ++k;
    CHECK(norm(r.position - e.reference_path[k].position) <= 1e-6);
  }
  CHECK(sim.last().reason == sim::EndReason::Stop);
  CHECK(norm(sim.last().position - e.goal.position) <= e.goal.radius_m);

  e.episode_id = "scenario";
  e.world = "world.json";
  const std::string line = sim::episodeToJson(e);
  const auto back = sim::parseEpisodes(line, "scenario.jsonl");
  REQUIRE(back.size() == 1);
  CHECK(sim::episodeToJson(back[0]) == line);
}

using Property =
    std::function<void(sim::Simulator&, const sim::Episode&, const instructions::ScenarioInfo&)>;

// Builds `seeds` episodes of the family in each world: most build, every one passes
// checkEpisode and the family's property.
void checkFamily(Family family, std::initializer_list<const char*> names, const Property& property,
                 int seeds = 10) {
  for (const char* name : names) {
    Place& p = place(name);
    INFO(instructions::toString(family) << " in " << name);
    REQUIRE(p.gen.available(family));
    int built = 0;
    for (int i = 0; i < seeds; ++i) {
      instructions::ScenarioInfo info;
      const auto e =
          p.gen.build(family, fsd::mixSeed(17, static_cast<std::uint64_t>(i)), nullptr, &info);
      if (!e) continue;
      ++built;
      CHECK(info.family == family);
      checkEpisode(p.sim, *e);
      property(p.sim, *e, info);
    }
    CHECK(built >= seeds * 8 / 10);
  }
}

double leastClearance(const sim::Simulator& sim, const sim::Episode& e) {
  double least = INFINITY;
  for (std::size_t i = 1; i < e.reference_path.size(); ++i) {
    const Vec3 a = e.reference_path[i - 1].position, b = e.reference_path[i].position;
    if (norm(b - a) > 0) least = std::min(least, sim.clearanceIndex().segmentClearance(a, b, 10));
  }
  return least;
}

// The least distance from the segment a-b to building `b`, sampled every 0.1 m.
double segmentDistance(const sim::Simulator& sim, int building, Vec3 a, Vec3 b) {
  double least = INFINITY;
  const double len = norm(b - a);
  for (double u = 0; u <= len; u += 0.1)
    least = std::min(least, distanceTo(sim, building, a + (u / len) * (b - a)));
  return least;
}

}  // namespace

TEST_CASE("family words: the six names, parsed back, anything else refused", "[scenarios]") {
  const auto all = instructions::allFamilies();
  REQUIRE(all.size() == static_cast<std::size_t>(instructions::kFamilyCount));
  std::vector<std::string> names;
  for (Family f : all) {
    names.push_back(instructions::toString(f));
    CHECK(instructions::parseFamily(instructions::toString(f)) == f);
  }
  CHECK(names ==
        std::vector<std::string>{"canyon", "graze", "thin", "occluded", "wall_start", "perturbed"});
  std::sort(names.begin(), names.end());
  std::string joined;
  for (const auto& n : names) joined += (joined.empty() ? "" : ", ") + n;
  CHECK(joined == instructions::kFamilyNames);
  for (const char* bad : {"", "Canyon", "wall-start", "wallstart", "canyon ", "graze,thin"})
    CHECK_FALSE(instructions::parseFamily(bad));
}

TEST_CASE("canyon: low down a street between buildings well above the flight", "[scenarios]") {
  checkFamily(Family::Canyon, {"downtown", "harbor"},
              [](sim::Simulator& sim, const sim::Episode& e, const auto& info) {
                REQUIRE(info.street >= 0);
                const auto& st = sim.world().streets[static_cast<std::size_t>(info.street)];
                const Vec2 d = st.to - st.from;
                const Vec2 a = (1.0 / norm(d)) * d, n{-a.y, a.x};
                const auto& buildings = sim.world().buildings;
                int flanked = 0;
                for (const auto& pose : e.reference_path) {
                  const Vec2 r = xy(pose.position) - st.from;
                  // Within the street's width (and 2 m of slack) of its centre line.
                  CHECK(std::abs(dot(r, n)) <= 0.5 * st.width + 2 + 1e-9);
                  CHECK(pose.position.z >= 2);
                  // A building (not a tree) on each side, within 7 m of the street's edge and
                  // at least 5 m above the UAV.
                  const Vec2 s = st.from + dot(r, a) * a;
                  bool side[2] = {false, false};
                  for (int k = 0; k < 2; ++k) {
                    const double sign = k == 0 ? 1 : -1;
                    const Vec2 edge = s + (sign * 0.5 * st.width) * n;
                    for (std::size_t b = 0; b < buildings.size() && !side[k]; ++b) {
                      if (buildings[b].shape == worlds::Shape::Tree ||
                          buildings[b].height < pose.position.z + 5 ||
                          dot(buildings[b].center - s, sign * n) <= 0)
                        continue;
                      side[k] = distanceTo(sim, static_cast<int>(b), {edge.x, edge.y, 2}) <= 7;
                    }
                  }
                  flanked += side[0] && side[1];
                }
                CHECK(flanked >= 0.8 * static_cast<double>(e.reference_path.size()));
              });
}

TEST_CASE("graze: the reference passes between 2 and 4.5 m from a building", "[scenarios]") {
  checkFamily(Family::Graze, {"park", "village", "industrial"},
              [](sim::Simulator& sim, const sim::Episode& e, const auto& info) {
                const double least = leastClearance(sim, e);
                CHECK(least >= 2 - 1e-3);
                CHECK(least <= 4.5);
                CHECK(std::abs(least - info.min_clearance_m) <= 1e-6);
              });
}

TEST_CASE("thin: the straight line passes a thin obstacle below its top", "[scenarios]") {
  checkFamily(Family::Thin, {"industrial", "park", "downtown"},
              [](sim::Simulator& sim, const sim::Episode& e, const auto& info) {
                REQUIRE(info.building >= 0);
                const auto& b = sim.world().buildings[static_cast<std::size_t>(info.building)];
                const Vec3 s = e.start.position;
                const double z = s.z;
                CHECK(z < b.height);
                // The straight start-goal line at one altitude, within 3 m of the obstacle.
                CHECK(e.reference_path.front().position.z == z);
                CHECK(segmentDistance(sim, info.building, s,
                                      {e.goal.position.x, e.goal.position.y, z}) <= 3);
                // Thin at that altitude: everything of the building there fits in a circle of
                // 3.5 m about its centroid (a 0.2 m grid).
                std::vector<Vec2> inside;
                const double reach = 0.5 * std::hypot(b.size.x, b.size.y) + 1;
                for (double x = b.center.x - reach; x <= b.center.x + reach; x += 0.2) {
                  for (double y = b.center.y - reach; y <= b.center.y + reach; y += 0.2) {
                    if (distanceTo(sim, info.building, {x, y, z}) == 0) inside.push_back({x, y});
                  }
                }
                REQUIRE_FALSE(inside.empty());
                Vec2 c;
                for (const Vec2& p : inside) c = c + (1.0 / static_cast<double>(inside.size())) * p;
                double r = 0;
                for (const Vec2& p : inside) r = std::max(r, norm(p - c));
                CHECK(r <= 3.5);
              });
}

TEST_CASE("occluded: the straight line to the goal is blocked", "[scenarios]") {
  checkFamily(Family::Occluded, {"downtown", "village"},
              [](sim::Simulator& sim, const sim::Episode& e, const auto& info) {
                CHECK_FALSE(sim.checkMove(e.start.position, e.goal.position).free);
                // The goal is beside the building that the instruction names last.
                REQUIRE(info.building >= 0);
                CHECK(e.landmarks.back() ==
                      sim.world().buildings[static_cast<std::size_t>(info.building)].id);
              });
}

TEST_CASE("wall_start: 1-4 m from a wall, facing it or beside it, never overlapping",
          "[scenarios]") {
  int facing = 0, beside = 0;
  checkFamily(Family::WallStart, {"industrial", "harbor"},
              [&](sim::Simulator& sim, const sim::Episode& e, const auto& info) {
                const Vec3 s = e.start.position;
                const double c = sim.clearance(s);
                CHECK(c >= 1);
                CHECK(c <= 4);
                CHECK(std::abs(c - info.start_clearance_m) <= 1e-9);
                CHECK_FALSE(sim.collisionWorld().overlap(s));
                // The heading against the direction to the nearest wall: 0 or 90 deg, within the
                // 15 deg of the heading lattice.
                const double h = 1e-3;
                const Vec2 grad{
                    sim.clearance(s + Vec3{h, 0, 0}) - sim.clearance(s - Vec3{h, 0, 0}),
                    sim.clearance(s + Vec3{0, h, 0}) - sim.clearance(s - Vec3{0, h, 0})};
                const double wall = worlds::radToDeg(std::atan2(-grad.y, -grad.x));
                const double off = std::abs(worlds::wrapDeg(e.start.yaw_deg - wall));
                CHECK((off <= 15.5 || std::abs(off - 90) <= 15.5));
                (off <= 15.5 ? facing : beside) += 1;
              });
  CHECK(facing > 0);
  CHECK(beside > 0);
}

TEST_CASE("perturbed: a data set episode with its start moved nearer the nearest surface",
          "[scenarios]") {
  checkFamily(Family::Perturbed, {"village", "harbor"},
              [](sim::Simulator& sim, const sim::Episode& e, const auto& info) {
                // The base episode, rebuilt as the data set builds it.
                instructions::EpisodeBuilder builder(sim, instructions::ScenarioConfig{}.episode);
                const auto base = builder.build(info.base_seed);
                REQUIRE(base);
                const double before = sim.clearance(base->start.position);
                const double after = sim.clearance(e.start.position);
                CHECK(after < before);
                CHECK(after >= 1 - 1e-6);
                CHECK(after <= 4 + 1e-6);
                CHECK(norm(e.goal.position - base->goal.position) == 0);
                CHECK(e.goal.radius_m == base->goal.radius_m);
              });
}

TEST_CASE("perturbEpisode: a given episode, its goal kept, and nullopt when already at a wall",
          "[scenarios]") {
  Place& p = place("downtown");
  instructions::EpisodeBuilder builder(p.sim);
  auto base = builder.build(3);
  REQUIRE(base);
  base->episode_id = "val_seen_0003";
  base->world = "worlds/downtown.json";
  base->split = "val_seen";
  const auto a = instructions::perturbEpisode(p.sim, *base, 5);
  REQUIRE(a);
  checkEpisode(p.sim, *a);
  CHECK(a->episode_id == base->episode_id);
  CHECK(a->world == base->world);
  CHECK(a->split == base->split);
  CHECK(norm(a->goal.position - base->goal.position) == 0);
  CHECK(p.sim.clearance(a->start.position) < p.sim.clearance(base->start.position));
  // Same seed, same bytes.
  const auto again = instructions::perturbEpisode(p.sim, *base, 5);
  REQUIRE(again);
  CHECK(sim::episodeToJson(*again) == sim::episodeToJson(*a));
  // A start already within 1.2 m leaves no room below it for the half metre of gain.
  instructions::ScenarioConfig close_config;
  close_config.perturb_max_clearance_m = 1.2;
  const auto close = instructions::perturbEpisode(p.sim, *base, 5, close_config);
  REQUIRE(close);
  CHECK(p.sim.clearance(close->start.position) <= 1.2 + 1e-6);
  CHECK_FALSE(instructions::perturbEpisode(p.sim, *close, 1));
  // A start inside a building cannot be moved out of it.
  sim::Episode inside = *base;
  inside.start.position = {p.sim.primitives().front().center.x, p.sim.primitives().front().center.y,
                           5};
  CHECK_FALSE(instructions::perturbEpisode(p.sim, inside, 1));
}

TEST_CASE("the same seed gives the same episode, whatever was built before", "[scenarios]") {
  Place& p = place("harbor");
  for (Family f : instructions::allFamilies()) {
    INFO(instructions::toString(f));
    const auto first = p.gen.build(f, 42);
    REQUIRE(first);
    for (std::uint64_t s = 0; s < 3; ++s) p.gen.build(f, s);
    for (Family g : instructions::allFamilies()) p.gen.build(g, 7);
    const auto second = p.gen.build(f, 42);
    REQUIRE(second);
    CHECK(sim::episodeToJson(*second) == sim::episodeToJson(*first));
    // A fresh generator over a fresh simulator of the same world agrees.
    sim::Simulator sim(p.sim.world());
    instructions::ScenarioGenerator gen(sim);
    const auto third = gen.build(f, 42);
    REQUIRE(third);
    CHECK(sim::episodeToJson(*third) == sim::episodeToJson(*first));
    // Another seed gives another episode.
    const auto other = p.gen.build(f, 43);
    REQUIRE(other);
    CHECK(sim::episodeToJson(*other) != sim::episodeToJson(*first));
  }
}

TEST_CASE("a world without thin obstacles or streets has no place for thin or canyon",
          "[scenarios]") {
  worlds::World w;
  for (int i = 0; i < 2; ++i) {
    worlds::Building b;
    b.id = "block" + std::to_string(i);
    b.shape = worlds::Shape::Box;
    b.center = {i * 60.0 - 30, 0};
    b.size = {30, 30};
    b.height = 40;
    w.buildings.push_back(b);
  }
  w.bounds = worlds::defaultBounds(w.buildings);
  sim::Simulator sim(w);
  instructions::ScenarioGenerator gen(sim);
  CHECK_FALSE(gen.available(Family::Thin));
  CHECK_FALSE(gen.build(Family::Thin, 1));
  CHECK_FALSE(gen.available(Family::Canyon));
  CHECK_FALSE(gen.build(Family::Canyon, 1));
  CHECK(gen.available(Family::WallStart));
  CHECK(gen.available(Family::Occluded));
  // A chimney between them is a thin obstacle.
  worlds::Building chimney;
  chimney.id = "chimney";
  chimney.shape = worlds::Shape::Cylinder;
  chimney.center = {0, 40};
  chimney.size = {3, 3};
  chimney.height = 30;
  w.buildings.push_back(chimney);
  sim::Simulator sim2(w);
  instructions::ScenarioGenerator gen2(sim2);
  CHECK(gen2.available(Family::Thin));
}

TEST_CASE("counters account for every attempt", "[scenarios]") {
  Place& p = place("downtown");
  instructions::ScenarioCounters c;
  int built = 0;
  for (std::uint64_t s = 0; s < 6; ++s) built += p.gen.build(Family::Occluded, s, &c).has_value();
  CHECK(c.attempts >= built);
  CHECK(c.attempts - built == c.no_site + c.no_target + c.no_path + c.bad_length + c.replay +
                                  c.unsafe + c.property + c.no_base);
}

// The figures of the manual: per family and example world, how many of N seeds (200; the
// environment's FSDVLN_SCEN_N) give an episode, and the time per episode. Hidden:
// `test_instructions "[.measure]"`.
TEST_CASE("scenario yield and time per family over the example worlds", "[.measure]") {
  const int n = std::getenv("FSDVLN_SCEN_N") ? std::atoi(std::getenv("FSDVLN_SCEN_N")) : 200;
  for (const char* name : {"downtown", "industrial", "park", "village", "harbor"}) {
    sim::Simulator sim(worlds::loadWorld(test::exampleWorld(name)));
    instructions::ScenarioGenerator gen(sim);
    for (Family f : instructions::allFamilies()) {
      instructions::ScenarioCounters c;
      int built = 0;
      std::vector<double> start_c, least_c, actions;
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < n; ++i) {
        instructions::ScenarioInfo info;
        if (const auto e = gen.build(f, static_cast<std::uint64_t>(i), &c, &info)) {
          ++built;
          start_c.push_back(info.start_clearance_m);
          least_c.push_back(info.min_clearance_m);
          actions.push_back(static_cast<double>(e->reference_actions.size()));
        }
      }
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      auto q = [](std::vector<double> v, double at) {
        if (v.empty()) return 0.0;
        std::sort(v.begin(), v.end());
        return v[static_cast<std::size_t>(at * static_cast<double>(v.size() - 1))];
      };
      std::printf(
          "%-10s %-10s sites %4d built %3d/%d  %.1f ms/episode  start clearance %.1f/%.1f/%.1f "
          "least %.1f/%.1f/%.1f actions %.0f/%.0f/%.0f (attempts %lld site %lld target %lld path "
          "%lld length %lld replay %lld unsafe %lld property %lld base %lld)\n",
          name, instructions::toString(f), gen.siteCount(f), built, n,
          built ? 1000 * s / built : 0.0, q(start_c, 0), q(start_c, 0.5), q(start_c, 1),
          q(least_c, 0), q(least_c, 0.5), q(least_c, 1), q(actions, 0), q(actions, 0.5),
          q(actions, 1), c.attempts, c.no_site, c.no_target, c.no_path, c.bad_length, c.replay,
          c.unsafe, c.property, c.no_base);
      std::fflush(stdout);
    }
  }
}
