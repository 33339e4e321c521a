#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <set>

#include "core/random.h"
#include "instructions/episode_builder.h"
#include "instructions/writer.h"
#include "test_world_fixtures.h"
#include "worlds/describe.h"

using namespace fsd;
using fsd::sim::Action;

namespace {

struct Fixture {
  sim::Simulator sim;
  instructions::EpisodeBuilder builder;
  std::vector<sim::Episode> episodes;
  explicit Fixture(worlds::World w, int n = 24) : sim(std::move(w)), builder(sim) {
    for (int i = 0; i < n; ++i) {
      auto e = builder.build(fsd::mixSeed(5, static_cast<std::uint64_t>(i)));
      REQUIRE(e);
      episodes.push_back(*e);
    }
  }
};

Fixture& downtown() {
  static Fixture f(test::smallCity(worlds::Style::Downtown));
  return f;
}

bool isTurn(Action a) {
  return a == Action::TurnLeft || a == Action::TurnRight;
}

double pathLength(const sim::Episode& e) {
  double l = 0;
  for (std::size_t i = 1; i < e.reference_path.size(); ++i) {
    l += norm(e.reference_path[i].position - e.reference_path[i - 1].position);
  }
  return l;
}

std::vector<Action> unmerge(const std::vector<Action>& actions) {
  std::vector<Action> out;
  for (Action a : actions) {
    const int n = a == Action::Forward9 ? 3 : a == Action::Forward6 ? 2 : 1;
    for (int k = 0; k < n; ++k) out.push_back(n > 1 ? Action::Forward3 : a);
  }
  return out;
}

}  // namespace

TEST_CASE(
    "oracle: every reference replays without collision, within the goal radius, pose for pose",
    "[episodes]") {
  for (const worlds::Style style : {worlds::Style::Downtown, worlds::Style::Village}) {
    Fixture local(test::smallCity(style), style == worlds::Style::Downtown ? 0 : 16);
    Fixture& f = style == worlds::Style::Downtown ? downtown() : local;
    sim::Simulator replay(f.sim.world());
    for (const sim::Episode& e : f.episodes) {
      INFO(e.instruction);
      replay.reset(e);
      REQUIRE(e.reference_path.size() == e.reference_actions.size());  // start + all but stop
      std::size_t k = 0;
      CHECK(norm(replay.last().position - e.reference_path[k].position) <= 1e-3);
      for (Action a : e.reference_actions) {
        const sim::StepRecord& r = replay.step(a);
        CHECK_FALSE(r.collided);
        if (a == Action::Stop) break;
        ++k;
        CHECK(norm(r.position - e.reference_path[k].position) <= 1e-3);
        CHECK(std::abs(worlds::wrapDeg(r.yaw_deg - e.reference_path[k].yaw_deg)) <= 1e-3);
      }
      CHECK(replay.last().reason == sim::EndReason::Stop);
      CHECK(norm(replay.last().position - e.goal.position) <= e.goal.radius_m);
    }
  }
}

TEST_CASE("merged actions reproduce the unmerged path", "[episodes]") {
  Fixture& f = downtown();
  sim::Simulator replay(f.sim.world());
  for (const sim::Episode& e : f.episodes) {
    const auto merged = instructions::replayActions(replay, e.start, e.reference_actions);
    const auto raw = instructions::replayActions(replay, e.start, unmerge(e.reference_actions));
    REQUIRE(merged);
    REQUIRE(raw);
    CHECK(raw->size() > merged->size());
    // Every merged waypoint is one of the unmerged ones, in order, and both end at the same pose.
    std::size_t j = 0;
    for (const sim::FilePose& p : *merged) {
      while (j < raw->size() && norm((*raw)[j].position - p.position) > 1e-6) ++j;
      CHECK(j < raw->size());
    }
    CHECK(norm(raw->back().position - merged->back().position) <= 1e-6);
  }
}

TEST_CASE("references look like the paper's: 50-150 m, mostly with turns, altitude band, merged",
          "[episodes]") {
  Fixture& f = downtown();
  int turned = 0;
  for (const sim::Episode& e : f.episodes) {
    CHECK(pathLength(e) >= 50);
    CHECK(pathLength(e) <= 150);
    CHECK(e.reference_actions.back() == Action::Stop);
    turned += std::any_of(e.reference_actions.begin(), e.reference_actions.end(), isTurn);
    for (std::size_t i = 1; i < e.reference_path.size(); ++i) {
      const double z = e.reference_path[i].position.z;
      // Only a ground start's climb runs below the band.
      if (e.reference_actions[i - 1] != Action::Ascend) CHECK(z >= 10 - 1e-9);
      CHECK(z <= 40 + 1e-9);
    }
    for (std::size_t i = 1; i < e.reference_actions.size(); ++i) {
      const bool both3 = e.reference_actions[i] == Action::Forward3 &&
                         e.reference_actions[i - 1] == Action::Forward3;
      CHECK_FALSE(both3);
    }
  }
  CHECK(turned >= 0.7 * static_cast<double>(f.episodes.size()));
}

TEST_CASE("instructions name the target's colour and shape, uniquely, and differ across seeds",
          "[episodes][instructions]") {
  Fixture& f = downtown();
  const auto& buildings = f.sim.world().buildings;
  std::set<std::string> texts;
  for (const sim::Episode& e : f.episodes) {
    INFO(e.instruction);
    REQUIRE_FALSE(e.landmarks.empty());
    const worlds::Building* target = f.sim.world().find(e.landmarks.back());
    REQUIRE(target);
    CHECK(e.instruction.find(std::string(worlds::toString(target->color))) != std::string::npos);
    CHECK(e.instruction.find(worlds::shapeNoun(*target)) != std::string::npos);
    const std::string d = worlds::describe(*target);
    CHECK(e.instruction.find(d.substr(4)) != std::string::npos);
    int index = static_cast<int>(target - buildings.data());
    CHECK(f.builder.landmarks().uniqueNear(index, e.goal.position));
    texts.insert(e.instruction);
  }
  CHECK(texts.size() == f.episodes.size());
}

TEST_CASE("clauses cover every action once, in order, and each turn's clause names its direction",
          "[episodes][instructions]") {
  Fixture& f = downtown();
  for (const sim::Episode& e : f.episodes) {
    INFO(e.instruction);
    REQUIRE_FALSE(e.clauses.empty());
    int next = 0;
    std::string joined;
    for (const sim::Clause& c : e.clauses) {
      CHECK(c.first == next);
      CHECK(c.last >= c.first);
      next = c.last + 1;
      joined += (joined.empty() ? "" : " ") + c.text;
      for (int i = c.first; i <= c.last; ++i) {
        const Action a = e.reference_actions[static_cast<std::size_t>(i)];
        if (a == Action::TurnLeft) CHECK(c.text.find("left") != std::string::npos);
        if (a == Action::TurnRight) CHECK(c.text.find("right") != std::string::npos);
      }
    }
    CHECK(next == static_cast<int>(e.reference_actions.size()));
    CHECK(joined == e.instruction);
  }
}

TEST_CASE("the writer has four template families and is deterministic from its seed",
          "[instructions]") {
  Fixture& f = downtown();
  const sim::Episode& e = f.episodes.front();
  instructions::Route route;
  route.actions = e.reference_actions;
  route.poses = e.reference_path;
  route.target =
      static_cast<int>(f.sim.world().find(e.landmarks.back()) - f.sim.world().buildings.data());
  std::set<std::string> texts;
  for (int family = 0; family < instructions::kTemplateFamilies; ++family) {
    fsd::Rng a(42), b(42);
    const auto wa = instructions::writeInstruction(f.builder.landmarks(), route, a, family);
    const auto wb = instructions::writeInstruction(f.builder.landmarks(), route, b, family);
    CHECK(wa.text == wb.text);
    CHECK(wa.family == family);
    texts.insert(wa.text);
  }
  CHECK(texts.size() == instructions::kTemplateFamilies);
}

TEST_CASE("the same seed gives the same episode", "[episodes]") {
  Fixture& f = downtown();
  const auto a = f.builder.build(fsd::mixSeed(5, 3));
  REQUIRE(a);
  CHECK(sim::episodeToJson(*a) == sim::episodeToJson(f.episodes[3]));
}
