// The SED's state features from poses and executed actions.
#include <catch2/catch.hpp>

#include "agent/fast/state.h"

using namespace fsd::agent::fast;
using fsd::sim::Action;

TEST_CASE("State features: egocentric position, relative yaw, turns and clause progress",
          "[fast][state]") {
  const double pi = 3.14159265358979323846;
  ProgressTracker t;
  // Start heading north (+y) at 20 m.
  t.reset({{10, 5, 20}, pi / 2, 20});
  StateVector f = t.features();
  REQUIRE(f[0] == Approx(0).margin(1e-12));
  REQUIRE(f[4] == Approx(1));
  REQUIRE(f[8] == 0);
  t.update(Action::Forward9, {{10, 14, 20}, pi / 2, 20});
  t.update(Action::TurnLeft, {{10, 14, 20}, pi / 2 + pi / 6, 20});
  t.update(Action::TurnLeft, {{10, 14, 20}, pi / 2 + pi / 3, 20});
  t.update(Action::TurnLeft, {{10, 14, 20}, pi, 20});  // now heading west
  t.update(Action::Forward6, {{4, 14, 20}, pi, 20});
  t.update(Action::Ascend, {{4, 14, 23}, pi, 23});
  t.update(Action::TurnRight, {{4, 14, 23}, pi - pi / 6, 23});
  t.update(Action::Forward3, {{4 - 3 * std::cos(pi / 6), 14 + 1.5, 23}, pi - pi / 6, 23});
  f = t.features();
  REQUIRE(f[0] == Approx(10.5));                      // 9 north, then 1.5 more
  REQUIRE(f[1] == Approx(6 + 3 * std::cos(pi / 6)));  // west is the start's left
  REQUIRE(f[2] == Approx(3));
  REQUIRE(f[3] == Approx(std::sin(pi / 3)));  // 60 deg left of the start heading
  REQUIRE(f[4] == Approx(std::cos(pi / 3)));
  REQUIRE(f[5] == Approx(23));
  REQUIRE(f[6] == 2);          // the left run, then the right turn
  REQUIRE(f[7] == Approx(3));  // forward_3 since the last turn
  REQUIRE(f[8] == 8);
  REQUIRE(t.actions().size() == 8);
  REQUIRE(t.actions().front() == Action::Forward9);
  t.reset({{0, 0, 1}, 0, 1});
  REQUIRE(t.features()[6] == 0);
  REQUIRE(t.actions().empty());
}
