#include <catch2/catch.hpp>

#include "core/error.h"
#include "sim/script_run.h"
#include "sim/simulator.h"
#include "sim_test_worlds.h"

using namespace fsd::sim;
using fsd::worlds::Vec3;

namespace {
std::string playToText(const std::vector<Action>& actions) {
  Simulator sim(fsd::test::testCity());
  std::string out =
      stepRecordJson(sim.reset(FilePose{{0, -20, 10}, 0}, Goal{{30, 0, 10}, 20})) + "\n";
  MetricsInput in;
  in.goal = *sim.goal();
  const auto outcome = runScript(sim, actions, in, MetricConvention::Textbook,
                                 [&](const StepRecord& r) { out += stepRecordJson(r) + "\n"; });
  return out + summaryJson(sim, outcome) + "\n";
}
}  // namespace

TEST_CASE("actions move the UAV by their effect and take simulated time", "[sim][simulator]") {
  Simulator sim(fsd::test::testCity());
  const StepRecord& s0 = sim.reset(FilePose{{0, -20, 10}, 90});
  CHECK(s0.step == 0);
  CHECK_FALSE(s0.action);
  CHECK_FALSE(s0.done);
  CHECK(*s0.clearance_m == Approx(std::hypot(10.0, 10.0)));  // the wall's corner (10, -10)
  CHECK(sim.step(Action::Forward9).position.y == -11);
  CHECK(sim.last().position.x == 0);  // exact: no drift at 90 degrees
  CHECK(sim.last().sim_time_s == Approx(3));
  sim.step(Action::TurnRight);
  CHECK(sim.last().yaw_deg == 60);
  CHECK(sim.last().sim_time_s == Approx(3 + 30.0 / 45));
  sim.step(Action::Ascend);
  CHECK(sim.last().altitude_m == 13);
  CHECK(sim.last().sim_time_s == Approx(3 + 30.0 / 45 + 1.5));
  sim.addHoverTime(0.25);
  sim.step(Action::Forward3);
  CHECK(sim.last().position.x == Approx(1.5));
  CHECK(sim.last().sim_time_s == Approx(3 + 30.0 / 45 + 1.5 + 0.25 + 1));
  sim.step(Action::Stop);
  CHECK(sim.done());
  CHECK(sim.last().reason == EndReason::Stop);
  CHECK(sim.last().step == 5);
  CHECK_THROWS_AS(sim.step(Action::Forward3), fsd::Error);
}

TEST_CASE("yaw wraps to -180 (exclusive) .. 180 (inclusive)", "[sim][simulator]") {
  Simulator sim(fsd::test::testCity());
  sim.reset(FilePose{{-20, -20, 10}, 180});
  CHECK(sim.last().yaw_deg == 180);
  sim.step(Action::TurnLeft);
  CHECK(sim.last().yaw_deg == -150);
  sim.reset(FilePose{{-20, -20, 10}, -180});
  CHECK(sim.last().yaw_deg == 180);
}

TEST_CASE("a move into the wall ends the episode as a collision with its contact",
          "[sim][simulator]") {
  Simulator sim(fsd::test::testCity());
  sim.reset(FilePose{{2, 0, 10}, 0});
  const StepRecord& r = sim.step(Action::Forward9);
  CHECK(r.collided);
  CHECK(r.done);
  CHECK(r.reason == EndReason::Collision);
  CHECK(r.contact->building == "wall");
  CHECK(r.position.x == Approx(9.45).margin(0.01));
  CHECK(r.sim_time_s == Approx(7.45 / 3).margin(0.01));
  CHECK(stepRecordJson(r).find("\"contact\":{\"point\":[10.0,") != std::string::npos);
}

TEST_CASE("a start inside a building is a collision at step 0", "[sim][simulator]") {
  Simulator sim(fsd::test::testCity());
  const StepRecord& r = sim.reset(FilePose{{50, 0, 5}, 0});
  CHECK(r.collided);
  CHECK(r.done);
  CHECK(r.reason == EndReason::Collision);
  CHECK(r.contact->building == "block");
  CHECK(*r.clearance_m == 0);
  const auto m = computeMetrics(sim.records(), MetricsInput{Goal{{50, 0, 5}, 20}, {}});
  CHECK_FALSE(m.success);
  CHECK(m.steps == 0);
}

TEST_CASE("descending into the ground is a collision with the ground", "[sim][simulator]") {
  Simulator sim(fsd::test::testCity());
  sim.reset(FilePose{{-20, -20, 4}, 0});
  sim.step(Action::Descend);
  CHECK_FALSE(sim.done());
  const StepRecord& r = sim.step(Action::Descend);
  CHECK(r.reason == EndReason::Collision);
  CHECK(r.contact->building == "ground");
  CHECK(r.altitude_m == Approx(0.55));
}

TEST_CASE("the step limit and the bounds end an episode", "[sim][simulator]") {
  Simulator sim(fsd::test::testCity());
  sim.reset(FilePose{{-20, -20, 10}, 0}, std::nullopt, 3);
  sim.step(Action::TurnLeft);
  sim.step(Action::TurnLeft);
  CHECK_FALSE(sim.done());
  CHECK(sim.step(Action::TurnLeft).reason == EndReason::StepLimit);

  // Default bounds: the buildings' extent plus 100 m; x reaches at most 160.
  sim.reset(FilePose{{155, 0, 10}, 0});
  CHECK(sim.step(Action::Forward9).reason == EndReason::OutOfBounds);
  CHECK(sim.reset(FilePose{{500, 0, 10}, 0}).reason == EndReason::OutOfBounds);
}

TEST_CASE("the same steps give the same bytes, later actions are counted as ignored",
          "[sim][simulator]") {
  const std::vector<Action> actions = {
      Action::Forward9, Action::TurnLeft, Action::Forward6, Action::Ascend, Action::TurnRight,
      Action::Forward9, Action::Forward9, Action::Forward9, Action::Stop,   Action::Forward3};
  const std::string a = playToText(actions), b = playToText(actions);
  CHECK(a == b);
  CHECK(a.find("\"ignored\":1") != std::string::npos);
  CHECK(a.find("{\"summary\":{\"steps\":") != std::string::npos);
}

TEST_CASE("planMove is the motion step() executes when nothing is in the way", "[sim][simulator]") {
  Simulator sim(fsd::test::testCity());
  sim.reset(FilePose{{-40, -60, 10}, 20});
  Vec3 p = sim.last().position;
  double yaw = sim.last().yaw_deg, t = 0;
  for (Action a : {Action::Forward9, Action::TurnLeft, Action::Forward3, Action::Ascend,
                   Action::TurnRight, Action::Forward6, Action::Descend, Action::Stop}) {
    const PlannedMove m = planMove(sim.config(), p, yaw, a);
    const StepRecord& r = sim.step(a);
    REQUIRE_FALSE(r.collided);
    CHECK(r.position.x == m.position.x);  // the same arithmetic, to the bit
    CHECK(r.position.y == m.position.y);
    CHECK(r.position.z == m.position.z);
    CHECK(r.yaw_deg == m.yaw_deg);
    CHECK(r.sim_time_s == Approx(t + m.duration_s));
    p = m.position;
    yaw = m.yaw_deg;
    t = r.sim_time_s;
  }
  CHECK(planMove(sim.config(), p, yaw, Action::Stop).duration_s == 0);
}
