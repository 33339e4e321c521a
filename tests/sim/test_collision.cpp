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

namespace {
// The least exact distance from the segment a-b to any of the primitives, by brute force.
double leastDistance(const std::vector<fsd::worlds::Primitive>& prims, Vec3 a, Vec3 b,
                     int samples = 20001) {
  double least = 1e9;
  for (int i = 0; i < samples; ++i) {
    const Vec3 q = a + (static_cast<double>(i) / (samples - 1)) * (b - a);
    for (const auto& p : prims) least = std::min(least, fsd::worlds::distance(p, q));
  }
  return least;
}
}  // namespace

TEST_CASE(
    "a move past a cylinder 200-300 m from the origin is blocked where the exact sphere first "
    "touches it (Bullet's float sweep passed 4.5 cm inside the radius)",
    "[sim][collision]") {
  const auto world = fsd::worlds::loadWorld(fsd::test::exampleWorld("downtown"));
  const auto prims = fsd::worlds::decompose(world);
  const CollisionWorld cw(world, prims);
  const Vec3 from{202.82807234859163, -210.4326441273959, 66.42900246820236};
  const Vec3 to{201.00783161667368, -213.50551623541574, 62.61375099503156};
  // The segment passes 0.445 m from building b0005's cylinder.
  CHECK(leastDistance(prims, from, to) == Approx(0.4453).margin(1e-3));
  const MoveCheck m = cw.checkMove(from, to);
  REQUIRE_FALSE(m.free);
  REQUIRE(m.contact);
  CHECK(m.contact->building == "b0005");
  // Where it stops (the margin added back) the sphere touches: the exact distance is the radius.
  const double length = norm(to - from);
  const Vec3 stop = from + (m.fraction + 0.05 / length) * (to - from);
  double at_stop = 1e9;
  for (const auto& p : prims) at_stop = std::min(at_stop, fsd::worlds::distance(p, stop));
  CHECK(at_stop == Approx(0.5).margin(1e-5));
  // The part flown keeps the radius, and the contact is on the cylinder, a radius from the
  // centre, the normal pointing from it to the centre.
  CHECK(leastDistance(prims, from, m.reached) >= 0.5);
  double on_surface = 1e9;
  for (const auto& p : prims) {
    on_surface = std::min(on_surface, std::abs(fsd::worlds::signedDistance(p, m.contact->point)));
  }
  CHECK(on_surface < 1e-6);
  CHECK(norm(m.contact->point - stop) == Approx(0.5).margin(1e-5));
  const Vec3 n = normalized(stop - m.contact->point);
  CHECK(dot(n, m.contact->normal) == Approx(1).margin(1e-6));
}

TEST_CASE(
    "a level move into a cylinder's side has its contact at the sphere's height (Bullet's was "
    "0.5 m above it)",
    "[sim][collision]") {
  const auto world = fsd::worlds::loadWorld(fsd::test::exampleWorld("demo"));
  const auto prims = fsd::worlds::decompose(world);
  const CollisionWorld cw(world, prims);
  const Vec3 from{73.85518042821722, 10.928218753678149, 32.21376656914814};
  const Vec3 to{79.92734629010168, 17.571170036486492, 32.21376656914814};
  const MoveCheck m = cw.checkMove(from, to);
  REQUIRE_FALSE(m.free);
  REQUIRE(m.contact);
  const Vec3 stop = from + (m.fraction + 0.05 / norm(to - from)) * (to - from);
  // A level move meets a vertical side: the contact at the centre's height, a radius away,
  // on the surface of a cylinder of the building it names, the normal horizontal.
  CHECK(m.contact->point.z == Approx(from.z).margin(1e-6));
  CHECK(norm(m.contact->point - stop) == Approx(0.5).margin(1e-5));
  CHECK(std::abs(m.contact->normal.z) < 1e-6);
  bool on_named_cylinder = false;
  for (const auto& p : prims) {
    if (p.kind != fsd::worlds::PrimitiveKind::Cylinder) continue;
    if (world.buildings[static_cast<std::size_t>(p.building)].id != m.contact->building) continue;
    on_named_cylinder =
        on_named_cylinder || std::abs(fsd::worlds::signedDistance(p, m.contact->point)) < 1e-6;
  }
  CHECK(on_named_cylinder);
  // The stop itself: the sphere there touches, and only just.
  double at_stop = 1e9;
  for (const auto& p : prims) at_stop = std::min(at_stop, fsd::worlds::distance(p, stop));
  CHECK(at_stop == Approx(0.5).margin(1e-5));
}

TEST_CASE("the sweep is exact against round frustums and box corners, not Bullet's hulls",
          "[sim][collision]") {
  // A cone of 10 m radius: Bullet's hull was a 24-gon inscribed in its base, up to 8.6 cm
  // inside it between two of its points; a box's corner was rounded by Bullet's 4 cm margin.
  fsd::worlds::Primitive cone;
  cone.kind = fsd::worlds::PrimitiveKind::Frustum;
  cone.round = true;
  cone.building = 0;
  cone.center = {0, 0, 0};
  cone.bottom_radius = 10;
  cone.height = 8;
  fsd::worlds::Primitive box;
  box.building = 1;
  box.center = {40, 0, 10};
  box.half = {5, 5, 10};
  const auto world = fsd::test::worldOf(
      R"({"id": "cone", "shape": "box", "center": [0, 0], "size": [1, 1], "height": 1},)"
      R"({"id": "box", "shape": "box", "center": [40, 0], "size": [1, 1], "height": 1})");
  const std::vector<fsd::worlds::Primitive> prims{cone, box};
  const CollisionWorld cw(world, prims);
  // Level moves along y at z = 1 past the cone's side, half-way between two hull points
  // (7.5 deg), where the cone's radius is 10 - 1.25 = 8.75 m: a gap of 1 mm under and over
  // the UAV radius.
  const double a = fsd::worlds::degToRad(7.5);
  const Vec3 u{std::cos(a), std::sin(a), 0}, along{-std::sin(a), std::cos(a), 0};
  // The distance from the centre at height z to a cone's side is (rho - r(z)) cos(slope).
  const double slope = std::atan(10.0 / 8.0), cos_slope = std::cos(slope);
  for (double gap : {-1e-3, 1e-3}) {
    const double rho = 8.75 + (0.5 + gap) / cos_slope;
    const Vec3 mid = rho * u + Vec3{0, 0, 1};
    const MoveCheck m = cw.checkMove(mid - 3.0 * along, mid + 3.0 * along);
    INFO("gap " << gap);
    CHECK(m.free == (gap > 0));
    if (!m.free) CHECK(m.contact->building == "cone");
  }
  // Diagonally past the box's vertical edge at (35, 5): 1 mm inside and outside the radius.
  for (double gap : {-1e-3, 1e-3}) {
    const double d = (0.5 + gap) / std::sqrt(2.0);
    const MoveCheck m = cw.checkMove({31 - d, 1 + d, 10}, {39 - d, 9 + d, 10});
    INFO("gap " << gap);
    CHECK(m.free == (gap > 0));
    if (!m.free) {
      CHECK(m.contact->building == "box");
      CHECK(m.contact->point.x == Approx(35).margin(1e-6));
      CHECK(m.contact->point.y == Approx(5).margin(1e-6));
    }
  }
}
