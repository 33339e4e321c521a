#include <catch2/catch.hpp>

#include "instructions/planner.h"
#include "test_world_fixtures.h"
#include "worlds/world_json.h"

using namespace fsd;
using fsd::instructions::mergeForwards;
using fsd::sim::Action;

TEST_CASE("runs of forward_3 merge into forward_9, then forward_6 or forward_3", "[planner]") {
  const std::vector<Action> raw = {Action::Ascend,   Action::Forward3, Action::Forward3,
                                   Action::Forward3, Action::Forward3, Action::Forward3,
                                   Action::TurnLeft, Action::Forward3, Action::Forward3,
                                   Action::Forward3, Action::Forward3};
  CHECK(mergeForwards(raw) == std::vector<Action>{Action::Ascend, Action::Forward9,
                                                  Action::Forward6, Action::TurnLeft,
                                                  Action::Forward9, Action::Forward3});
  CHECK(mergeForwards({}).empty());
}

TEST_CASE("the planner reaches a goal round a building with every move free and clear",
          "[planner]") {
  sim::Simulator sim(worlds::loadWorld(test::exampleWorld("demo")));
  instructions::Planner planner(sim);
  // Along the east-west street at 16 m, then to the north side of the blocks.
  const instructions::PlanPose start{{-100, 0, 16}, 0};
  const worlds::Vec3 goal{40, 45, 16};
  const auto plan = planner.plan(start, goal);
  REQUIRE(plan);
  CHECK(plan->expanded <= planner.config().max_expanded);
  instructions::PlanPose p = start;
  bool turned = false;
  for (Action a : plan->actions) {
    const instructions::PlanPose q = instructions::applyAction(p, a);
    CHECK(sim.checkMove(p.position, q.position).free);
    CHECK(sim.clearance(q.position) >= planner.config().clearance_margin_m);
    CHECK(q.position.z >= 10);
    CHECK(q.position.z <= 40);
    turned |= a == Action::TurnLeft || a == Action::TurnRight;
    p = q;
  }
  CHECK(turned);
  CHECK(std::hypot(p.position.x - goal.x, p.position.y - goal.y) <=
        planner.config().goal_tolerance_m);
}

TEST_CASE("a hopeless goal costs at most the cap on expanded nodes", "[planner]") {
  sim::Simulator sim(worlds::loadWorld(test::exampleWorld("demo")));
  instructions::PlannerConfig c;
  c.max_expanded = 500;
  instructions::Planner planner(sim, c);
  // Inside the tall white tiered tower: never reachable.
  CHECK_FALSE(planner.plan({{-100, 0, 16}, 0}, {-25, -25, 16}));
}
