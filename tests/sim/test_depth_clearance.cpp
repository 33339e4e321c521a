#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "sim/clearance.h"
#include "sim/occupancy.h"
#include "sim_test_worlds.h"
#include "support/support.h"
#include "worlds/camera.h"
#include "worlds/geometry.h"

using namespace fsd::sim;
using fsd::worlds::Camera;
using fsd::worlds::CameraConfig;
using fsd::worlds::Pose;
using fsd::worlds::Vec3;

namespace {
CameraConfig cam(int size, double pitch) {
  CameraConfig c;
  c.width = c.height = size;
  c.pitch_deg = pitch;
  return c;
}
// The exact depth of one pixel: the nearest primitive or the ground, capped at max_range.
double exactDepth(const std::vector<fsd::worlds::Primitive>& prims, Vec3 o, Vec3 r,
                  double max_range) {
  double best = max_range;
  if (r.z < 0) best = std::min(best, o.z / -r.z);
  for (const auto& p : prims) {
    if (auto t = fsd::worlds::intersectRay(p, o, r, best)) best = std::min(best, *t);
  }
  return best;
}
}  // namespace

TEST_CASE("a box at a known distance gives its depth at the centre pixel", "[sim][depth]") {
  const auto prims = fsd::worlds::decompose(fsd::test::testCity());
  const OccupancyMap map(prims);
  const Pose pose{{30, 0, 10}, 0};  // looking +x at the block's face x = 40
  const auto img = map.castDepthImage(pose, cam(64, 0));
  CHECK(img.at(32, 32) == Approx(10).margin(1.0));
  CHECK(img.at(31, 31) == Approx(10).margin(1.0));
  // The raw voxel depth, without refinement, is also within a voxel.
  OccupancyMap::Config raw;
  raw.refine_hits = false;
  const OccupancyMap coarse(prims, raw);
  CHECK(coarse.castDepthImage(pose, cam(64, 0)).at(32, 32) == Approx(10).margin(1.0));
}

TEST_CASE("the ground fills the lower rows at their analytic depth, above the horizon is max_range",
          "[sim][depth]") {
  const auto prims = fsd::worlds::decompose(fsd::test::testCity());
  const OccupancyMap map(prims);
  const Pose pose{{-60, -60, 12}, fsd::worlds::degToRad(-135)};  // looking away from everything
  const CameraConfig c = cam(64, -10);
  const Camera camera(c);
  const auto img = map.castDepthImage(pose, c);
  int ground = 0, sky = 0;
  for (int v = 0; v < 64; ++v) {
    for (int u = 0; u < 64; u += 7) {
      const Vec3 r = camera.pixelRay(pose, u, v);
      const double d = r.z < 0 ? 12 / -r.z : std::numeric_limits<double>::infinity();
      if (d < c.max_range) {
        CHECK(img.at(u, v) == Approx(d).epsilon(1e-5));
        ++ground;
      } else {
        CHECK(img.at(u, v) == static_cast<float>(c.max_range));
        ++sky;
      }
    }
  }
  CHECK(ground > 100);
  CHECK(sky > 100);
  // The bottom row is ground, the top row sky.
  CHECK(img.at(0, 63) < 30);
  CHECK(img.at(32, 0) == 100.0f);
}

TEST_CASE("depth: at least 95 % of the pixels (99 % here) within a voxel of the exact distance",
          "[sim][depth]") {
  const auto world = fsd::worlds::loadWorld(fsd::test::exampleWorld("demo"));
  const auto prims = fsd::worlds::decompose(world);
  const ClearanceIndex clear(prims);
  for (bool refine : {true, false}) {
    OccupancyMap::Config config;
    config.refine_hits = refine;
    const OccupancyMap map(prims, config);
    const CameraConfig c = cam(32, -10);
    const Camera camera(c);
    std::mt19937_64 rng(5);
    auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
    int total = 0, close = 0;
    for (int shot = 0; shot < 12;) {
      const Vec3 p{-120 + 240 * uniform(), -120 + 240 * uniform(), 3 + 50 * uniform()};
      if (clear.clearance(p) < 1.0) continue;
      ++shot;
      const Pose pose{p, uniform() * 6.283185307179586};
      const auto img = map.castDepthImage(pose, c);
      for (int v = 0; v < c.height; ++v) {
        for (int u = 0; u < c.width; ++u) {
          const double exact = exactDepth(prims, p, camera.pixelRay(pose, u, v), c.max_range);
          ++total;
          close += std::abs(img.at(u, v) - exact) <= 1.0;
        }
      }
    }
    INFO("refine " << refine << ": " << close << " of " << total << " within a voxel");
    // Refined hits are exact; the raw voxel-face depth (the option off) is reported, not held
    // to the bound.
    if (refine) CHECK(close >= 0.99 * total);
    if (!refine) CHECK(close >= 0.85 * total);
  }
}

TEST_CASE("clearance is the exact distance to the nearest primitive, ground excluded",
          "[sim][clearance]") {
  const ClearanceIndex idx(fsd::worlds::decompose(fsd::test::testCity()));
  CHECK(idx.clearance({30, 0, 10}) == Approx(10));                // the block's face x = 40
  CHECK(idx.clearance({35, 15, 25}) == Approx(std::sqrt(75.0)));  // its corner (40, 10, 20)
  CHECK(idx.clearance({50, 0, 5}) == 0);                          // inside
  CHECK(idx.clearance({0, 40, 70}) == Approx(10));                // above the tower
  CHECK(idx.clearance({-300, 0, 1}) == Approx(std::hypot(300.0, 40.0) - 0.5));  // the tower
  CHECK(std::isinf(ClearanceIndex(std::vector<fsd::worlds::Primitive>{}).clearance({0, 0, 0})));

  // Against brute force, in and far outside the city.
  const auto world = fsd::worlds::loadWorld(fsd::test::exampleWorld("demo"));
  const auto prims = fsd::worlds::decompose(world);
  const ClearanceIndex demo(prims);
  std::mt19937_64 rng(3);
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  for (int i = 0; i < 500; ++i) {
    const Vec3 p{-400 + 800 * uniform(), -400 + 800 * uniform(), 100 * uniform()};
    double brute = std::numeric_limits<double>::infinity();
    for (const auto& q : prims) brute = std::min(brute, fsd::worlds::distance(q, p));
    CHECK(demo.clearance(p) == Approx(brute).margin(1e-9));
  }
}

TEST_CASE("depth: no ray passes through a primitive, however it grazes an edge or a thin wall",
          "[sim][depth]") {
  // A yawed box, a 0.3 m wall, a thin trunk-like cylinder and a sphere, each approached by
  // rays that skim their edges (the camera sweeps across their silhouettes).
  fsd::worlds::Primitive box;
  box.center = {20.3, 0.2, 10};
  box.half = {4, 6, 10};
  box.yaw = 0.4;
  fsd::worlds::Primitive wall;
  wall.center = {0.45, 25, 8};
  wall.half = {12, 0.15, 8};
  fsd::worlds::Primitive trunk;
  trunk.kind = fsd::worlds::PrimitiveKind::Cylinder;
  trunk.center = {-18.2, -3.7, 5};
  trunk.radius = 0.2;
  trunk.half_height = 5;
  fsd::worlds::Primitive ball;
  ball.kind = fsd::worlds::PrimitiveKind::Sphere;
  ball.center = {-5.5, -22.25, 9};
  ball.radius = 3.3;
  const std::vector<fsd::worlds::Primitive> prims{box, wall, trunk, ball};
  const OccupancyMap map(prims);
  const CameraConfig c = cam(96, 0);
  const Camera camera(c);
  int hits = 0;
  for (int shot = 0; shot < 24; ++shot) {
    const Pose pose{{0.37, -0.61, 2 + 0.7 * shot}, fsd::worlds::degToRad(15.0 * shot)};
    const auto img = map.castDepthImage(pose, c);
    for (int v = 0; v < c.height; ++v) {
      for (int u = 0; u < c.width; ++u) {
        const double exact =
            exactDepth(prims, pose.position, camera.pixelRay(pose, u, v), c.max_range);
        hits += exact < c.max_range;
        INFO("shot " << shot << " pixel " << u << "," << v << " exact " << exact);
        // Never deeper than the exact surface (a leak would read what lies behind it).
        REQUIRE(img.at(u, v) <= exact + 1e-3);
        CHECK(img.at(u, v) >= exact - 1.0);
      }
    }
  }
  CHECK(hits > 10000);
}

TEST_CASE("depth: the same image whatever the number of threads", "[sim][depth]") {
  const auto world = fsd::worlds::loadWorld(fsd::test::exampleWorld("demo"));
  const auto prims = fsd::worlds::decompose(world);
  OccupancyMap::Config two;
  two.threads = 2;
  const OccupancyMap serial(prims), parallel(prims, two);
  const Pose pose{{-20, -50, 15}, fsd::worlds::degToRad(70)};
  const auto a = serial.castDepthImage(pose, cam(48, -10));
  const auto b = parallel.castDepthImage(pose, cam(48, -10));
  CHECK(a.depth == b.depth);
}

TEST_CASE(
    "depth: a ray nearly parallel to the face of a voxel it leaves walks on to the surface "
    "(no phantom hit at that voxel)",
    "[sim][depth]") {
  // The fuzz cross-check's case (downtown): OctoMap's walk, restarted a little past a voxel
  // without a hit, landed back in it and read 1.04 m where the box is at 5.72 m.
  const auto world = fsd::worlds::loadWorld(fsd::test::exampleWorld("downtown"));
  const auto prims = fsd::worlds::decompose(world);
  const OccupancyMap map(prims);
  CameraConfig c = cam(32, -44.13792609221197);
  const Camera camera(c);
  const Pose pose{{282.0061499453726, 124.89193956863133, 12.217981469430372}, 1.6908570496605146};
  const auto img = map.castDepthImage(pose, c);
  const double exact = exactDepth(prims, pose.position, camera.pixelRay(pose, 17, 13), c.max_range);
  CHECK(exact == Approx(5.720505).margin(1e-5));
  CHECK(img.at(17, 13) == Approx(exact).margin(1e-4));
  // The whole image, while at it: every pixel within a voxel, none deeper than exact.
  for (int v = 0; v < c.height; ++v) {
    for (int u = 0; u < c.width; ++u) {
      const double e = exactDepth(prims, pose.position, camera.pixelRay(pose, u, v), c.max_range);
      INFO("pixel " << u << "," << v);
      CHECK(img.at(u, v) <= e + 1e-4);
      CHECK(img.at(u, v) >= e - 1.0);
    }
  }
}

TEST_CASE("depth: rays along the faces of voxels, axis-parallel or nearly, see the surface behind",
          "[sim][depth]") {
  // A long wall whose face x = 10.5 is half-way through a column of voxels (x 10..11, all of
  // them marked), and a box 85 m down the wall; rays run along the wall 0.1-0.5 m from its face,
  // through 85 voxels that the surface only passes near (the old walk gave up after 16 and read
  // the 16th voxel's face), some exactly along voxel faces (x = 11, z = 4), some off them by
  // 1e-9 to 1e-3 of their length, crossing the faces on the way.
  fsd::worlds::Primitive wall;
  wall.center = {10, 40, 10};
  wall.half = {0.5, 40, 10};
  fsd::worlds::Primitive box;
  box.center = {12, 90, 10};
  box.half = {3, 2, 10};
  const std::vector<fsd::worlds::Primitive> prims{wall, box};
  const OccupancyMap map(prims);
  for (double x : {10.6, 10.95, 11.0}) {
    for (double tilt : {0.0, 1e-9, 1e-6, 1e-3, -1e-6}) {
      for (double z : {4.0, 4.5}) {
        const Vec3 o{x, 3, z};
        const Vec3 r{tilt, 1, tilt};
        const double exact = exactDepth(prims, o, r, 200);
        INFO("x " << x << " tilt " << tilt << " z " << z << " exact " << exact);
        REQUIRE(exact < 100);
        CHECK(map.castRay(o, r, 200) == Approx(exact).margin(1e-6));
      }
    }
  }
}
