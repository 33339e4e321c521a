#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "sim/collision_world.h"
#include "sim_test_worlds.h"
#include "support/support.h"
#include "worlds/geometry.h"
#include "worlds/world_json.h"

using namespace fsd::sim;
using fsd::worlds::Vec3;

TEST_CASE("a 9 m move at a 0.3 m wall stops before it", "[sim][collision]") {
  const auto world = fsd::test::testCity();
  const CollisionWorld cw(world);
  const MoveCheck m = cw.checkMove({3, 0, 10}, {12, 0, 10});  // ends past the wall
  REQUIRE_FALSE(m.free);
  REQUIRE(m.contact);
  CHECK(m.contact->building == "wall");
  CHECK(m.contact->point.x == Approx(10).margin(0.01));
  CHECK(m.contact->normal.x == Approx(-1).margin(1e-3));
  CHECK(m.reached.x == Approx(10 - 0.5 - 0.05).margin(0.01));
  CHECK(m.fraction == Approx((9.45 - 3) / 9).margin(0.01));
  // A move that stops short of the wall is free.
  CHECK(cw.checkMove({3, 0, 10}, {9.4, 0, 10}).free);
}

TEST_CASE("a diagonal move clipping a corner is blocked", "[sim][collision]") {
  const CollisionWorld cw(fsd::test::testCity());
  // The block's corner is at (40, 10); the segment runs along (1, 1) outside the block and passes
  // 0.35 m from the corner, closer than the radius, never entering the block's footprint.
  const double d = 0.35 / std::sqrt(2.0);
  const MoveCheck m = cw.checkMove({36 - d, 6 + d, 5}, {44 - d, 14 + d, 5});
  CHECK_FALSE(m.free);
  CHECK(m.contact->building == "block");
  // 0.6 m from the corner: free.
  const double e = 0.6 / std::sqrt(2.0);
  CHECK(cw.checkMove({36 - e, 6 + e, 5}, {44 - e, 14 + e, 5}).free);
}

TEST_CASE("a thin tower stops a long move through it", "[sim][collision]") {
  const CollisionWorld cw(fsd::test::testCity());
  const MoveCheck m = cw.checkMove({-5, 40, 30}, {4, 40, 30});
  CHECK_FALSE(m.free);
  CHECK(m.contact->building == "tower");
  CHECK(m.reached.x < -1);
}

TEST_CASE("rooftop grazes: just above the roof is free, just below is a collision",
          "[sim][collision]") {
  const CollisionWorld cw(fsd::test::testCity());
  CHECK(cw.checkMove({35, 0, 20.52}, {65, 0, 20.52}).free);
  const MoveCheck low = cw.checkMove({35, 0, 20.48}, {44, 0, 20.48});
  CHECK_FALSE(low.free);
  CHECK(low.contact->building == "block");
  CHECK(low.contact->normal.z > 0.9);  // the roof's edge, from just below its top
}

TEST_CASE("a descent into the ground is a ground contact", "[sim][collision]") {
  const CollisionWorld cw(fsd::test::testCity());
  const MoveCheck m = cw.checkMove({-20, -20, 2}, {-20, -20, -1});
  CHECK_FALSE(m.free);
  CHECK(m.contact->building == "ground");
  CHECK(m.contact->normal.z == 1);
  CHECK(m.reached.z == Approx(0.5 + 0.05));
}

TEST_CASE("a start inside a building overlaps, and every move from it is blocked at once",
          "[sim][collision]") {
  const CollisionWorld cw(fsd::test::testCity());
  const auto c = cw.overlap({50, 0, 5});
  REQUIRE(c);
  CHECK(c->building == "block");
  const MoveCheck m = cw.checkMove({50, 0, 5}, {50, 0, 50});
  CHECK_FALSE(m.free);
  CHECK(m.fraction == 0);
  CHECK_FALSE(cw.overlap({30, 0, 5}));
  CHECK(cw.overlap({30, 0, 0.3})->building == "ground");
}

namespace {
double uniform(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}
}  // namespace

TEST_CASE("fuzz: no position a random flight calls free lies within a radius of a primitive",
          "[sim][collision]") {
  for (const char* name : {"demo", "downtown", "harbor"}) {
    const auto world = fsd::worlds::loadWorld(fsd::test::exampleWorld(name));
    const auto prims = fsd::worlds::decompose(world);
    const CollisionWorld cw(world, prims);
    std::mt19937_64 rng(42);
    const auto& b = world.bounds;
    int moves = 0, blocked = 0;
    for (int flight = 0; flight < 40; ++flight) {
      Vec3 p{b.min.x + uniform(rng) * (b.max.x - b.min.x),
             b.min.y + uniform(rng) * (b.max.y - b.min.y), 1 + uniform(rng) * 60};
      if (cw.overlap(p)) continue;
      for (int k = 0; k < 25; ++k) {
        const double yaw = uniform(rng) * 6.283185307179586;
        const double len = 3 + 6 * uniform(rng);
        const Vec3 to =
            p + Vec3{len * std::cos(yaw), len * std::sin(yaw), (uniform(rng) - 0.5) * 6};
        const MoveCheck m = cw.checkMove(p, to);
        ++moves;
        // Every point of the safe part of the move keeps the sphere out of every primitive.
        for (double f = 0; f <= 1.0; f += 0.125) {
          const Vec3 q = p + f * (m.reached - p);
          double nearest = 1e9;
          for (const auto& prim : prims)
            nearest = std::min(nearest, fsd::worlds::signedDistance(prim, q));
          CHECK(nearest > 0.5 - 0.02);
          CHECK(q.z > 0.5 - 1e-6);
        }
        if (!m.free) {
          ++blocked;
          break;
        }
        p = to;
      }
    }
    CHECK(moves > 100);
    CHECK(blocked > 0);
  }
}
