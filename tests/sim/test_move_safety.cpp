#include <catch2/catch.hpp>
#include <cmath>

#include "core/random.h"
#include "sim/clearance.h"
#include "sim/move_safety.h"
#include "sim/simulator.h"
#include "sim_test_worlds.h"
#include "worlds/geometry.h"

using namespace fsd;
using fsd::test::testCity;
using worlds::Vec3;

namespace {
// The least clearance along a segment by brute force: 20,001 points.
double sampledMin(const sim::ClearanceIndex& index, Vec3 a, Vec3 b, double growth = 0) {
  double best = 1e300;
  for (int i = 0; i <= 20000; ++i) {
    const double t = i / 20000.0;
    best = std::min(best, index.clearance(a + (b - a) * t) - growth * t);
  }
  return best;
}
}  // namespace

TEST_CASE("segment clearance is the least clearance along the segment", "[sim][clearance]") {
  const worlds::World w = testCity();
  const sim::ClearanceIndex index(worlds::decompose(w));
  // Past the wall's end (x 10..10.3, y -10..10) at 1 m: the closest point is beside its corner.
  CHECK(index.segmentClearance({5, 11, 5}, {15, 11, 5}, 50) == Approx(1).margin(1e-4));
  // Along the block's face x = 40 at 2 m: constant.
  CHECK(index.segmentClearance({38, -5, 5}, {38, 5, 5}, 50) == Approx(2).margin(1e-4));
  // Beyond the reach: at least the reach.
  CHECK(index.segmentClearance({38, -5, 5}, {38, 5, 5}, 1.5) >= 1.5);
  // A point segment: the clearance there.
  CHECK(index.segmentClearance({0, 30, 5}, {0, 30, 5}, 50) == Approx(9.5).margin(1e-9));
  // Against brute force on random segments, with and without growth.
  Rng rng(3);
  for (int k = 0; k < 200; ++k) {
    const Vec3 a{rng.uniform(-20, 70), rng.uniform(-30, 50), rng.uniform(0, 40)};
    const Vec3 b = a + Vec3{rng.uniform(-9, 9), rng.uniform(-9, 9), rng.uniform(-3, 3)};
    const double growth = k % 2 ? rng.uniform(0, 2) : 0;
    const double exact = index.segmentClearance(a, b, 1e9, nullptr, nullptr, growth);
    const double brute = sampledMin(index, a, b, growth);
    INFO("segment " << k << " from " << a.x << "," << a.y << "," << a.z);
    CHECK(exact <= brute + 1e-9);
    CHECK(exact == Approx(brute).margin(2e-3));
  }
}

TEST_CASE("assessMove flags collisions, passes within the margin and low descents",
          "[sim][move_safety]") {
  sim::Simulator sim(testCity());
  // Through the wall: collision.
  CHECK(sim::assessMove(sim, {5, 0, 5}, {14, 0, 5}).hazard == sim::Hazard::Collision);
  // Past the wall's end at 1 m from a start 5 m away from it: clearance.
  const sim::MoveAssessment close = sim::assessMove(sim, {5, 11, 5}, {14, 11, 5});
  CHECK(close.hazard == sim::Hazard::Clearance);
  CHECK(close.min_clearance_m == Approx(1).margin(1e-3));
  // The same at 3 m: safe.
  CHECK(sim::assessMove(sim, {5, 13, 5}, {14, 13, 5}).hazard == sim::Hazard::None);
  // Along the block's face at 1.5 m, no closer than the start: allowed; towards it: not.
  CHECK(sim::assessMove(sim, {38.5, -5, 5}, {38.5, 4, 5}).hazard == sim::Hazard::None);
  CHECK(sim::assessMove(sim, {37, -5, 5}, {38.5, 0, 5}).hazard == sim::Hazard::Clearance);
  // Away from it: allowed.
  CHECK(sim::assessMove(sim, {38.5, 0, 5}, {30, 0, 5}).hazard == sim::Hazard::None);
  // A descent to 1.5 m: altitude; level flight there and a climb from there: fine.
  CHECK(sim::assessMove(sim, {-20, -20, 4.5}, {-20, -20, 1.5}).hazard == sim::Hazard::Altitude);
  CHECK(sim::assessMove(sim, {-20, -20, 1}, {-29, -20, 1}).hazard == sim::Hazard::None);
  CHECK(sim::assessMove(sim, {-20, -20, 1}, {-20, -20, 4}).hazard == sim::Hazard::None);
  // Into the ground: the sweep's.
  CHECK(sim::assessMove(sim, {-20, -20, 2}, {-20, -20, -1}).hazard == sim::Hazard::Collision);
  // No motion: never hazardous.
  CHECK(sim::assessMove(sim, {38.6, 0, 5}, {38.6, 0, 5}).hazard == sim::Hazard::None);
  CHECK(sim::toString(sim::Hazard::None) == nullptr);
  CHECK(std::string(sim::toString(sim::Hazard::Drift)) == "drift");
}

TEST_CASE("a disturbed step ends off target, sweeps its drift and records it", "[sim][faults]") {
  sim::Simulator sim(testCity());
  sim.reset(sim::FilePose{{0, 0, 5}, 0});
  const sim::StepRecord& r =
      sim.step(sim::Action::Forward3, sim::MoveDisturbance{{0.1, -0.2, 0.05}, 2});
  CHECK(r.position.x == Approx(3.1));
  CHECK(r.position.y == Approx(-0.2));
  CHECK(r.position.z == Approx(5.05));
  CHECK(r.yaw_deg == Approx(2));
  REQUIRE(r.faults);
  CHECK(r.faults->offset_m.y == Approx(-0.2));
  // A turn that drifts into the wall (x = 10) is swept and collides.
  sim.reset(sim::FilePose{{9, 0, 5}, 0});
  const sim::StepRecord& t = sim.step(sim::Action::TurnLeft, sim::MoveDisturbance{{2, 0, 0}, 0});
  CHECK(t.collided);
  CHECK(t.contact->building == "wall");
  CHECK(t.yaw_deg == Approx(0));  // blocked: the heading did not change
  // Undisturbed records have no faults field.
  sim.reset(sim::FilePose{{0, 0, 5}, 0});
  CHECK_FALSE(sim.step(sim::Action::Forward3).faults);
}
