// The fuzz cross-check of collisions and depth (sim/crosscheck.h): on every shipped world on a
// CI budget, no disagreement at all, with no allowance for Bullet's shapes (the sweep is exact
// against the primitives); disagreements found, and described, when the exact geometry is not
// the simulator's. The long job: FSDVLN_FUZZ_MOVES=100000 (moves per world, and optionally
// FSDVLN_FUZZ_SEED) makes the first test a longer fuzz that prints its reports
// (docs/internals/crosscheck.md).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "sim/crosscheck.h"
#include "sim/simulator.h"
#include "sim_test_worlds.h"
#include "support/support.h"
#include "worlds/geometry.h"
#include "worlds/world_json.h"

using namespace fsd::sim;
using fsd::worlds::Vec3;

namespace {
std::vector<std::string> shippedWorlds() {
  std::vector<std::string> files;
  for (const auto& e :
       std::filesystem::directory_iterator(fsd::test::sourcePath("worlds/examples"))) {
    if (e.path().extension() == ".json") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

long long movesFromEnv(long long fallback) {
  const char* s = std::getenv("FSDVLN_FUZZ_MOVES");
  if (!s || !*s) return fallback;
  const long long n = std::atoll(s);
  return n > 0 ? n : fallback;
}

// The primitives of a world moved by `shift` (indices, building numbers and sizes kept).
std::vector<fsd::worlds::Primitive> shifted(std::vector<fsd::worlds::Primitive> ps, Vec3 shift) {
  for (auto& p : ps) p.center = p.center + shift;
  return ps;
}

bool anyOfKind(const FuzzReport& r, const std::string& kind) {
  return r.by_kind.count(kind) && r.by_kind.at(kind) > 0;
}

long long countOf(const FuzzReport& r, const std::string& kind) {
  return r.by_kind.count(kind) ? r.by_kind.at(kind) : 0;
}

// What the fuzz must find on the shipped worlds: nothing, with nothing allowed for Bullet's
// shapes or for grazing rays. The sweep is exact against the primitives (to 1e-6 m) and every
// depth pixel is the exact ray-primitive distance (in floats): the three simulator issues the
// fuzz found (Bullet's float sweep missing cylinders far from the origin, Bullet's contact
// points on cylinders, phantom depth hits where the ray walk re-entered the voxel it had just
// left) are fixed, and held at zero (docs/internals/crosscheck.md, "Findings").
void checkShipped(const FuzzReport& r) {
  for (const char* kind : {"free_too_close", "flown_too_close", "blocked_no_touch",
                           "contact_off_surface", "contact_off_sphere", "depth"}) {
    INFO(kind);
    CHECK(countOf(r, kind) == 0);
  }
  CHECK(r.disagreement_count == 0);
  CHECK(r.depth_pixels_off == 0);
  CHECK(r.min_free_gap_m >= -1e-4);
  CHECK(r.max_blocked_gap_m <= 1e-4);
  CHECK(r.max_depth_error_m <= 1e-4);  // 3.8e-6 m in the long job: max_range 100 in floats
}

// The CI fuzz: 1,000 moves per shipped world, or FSDVLN_FUZZ_MOVES (and FSDVLN_FUZZ_SEED) for
// the long job. Strict: moves held to 0.1 mm without Bullet's shape model (the sweep resolves
// to 1e-6 m, the checker's segment search to 1e-5 m), and depth compared both ways at every
// pixel, the grazing rules off (docs/internals/crosscheck.md, "Tolerances").
FuzzConfig ciConfig(bool long_job, std::uint64_t seed = 1) {
  FuzzConfig config;
  config.moves = long_job ? movesFromEnv(1000) : 1000;
  config.seed = seed;
  if (const char* s = std::getenv("FSDVLN_FUZZ_SEED"); long_job && s && *s) {
    config.seed = std::strtoull(s, nullptr, 10);
  }
  config.bullet_allowances = false;
  config.move_tol_m = 1e-4;
  config.depth_grazing_deg = 90;
  config.depth_graze_run_voxels = 1000;
  config.depth_clip_m = 0;
  return config;
}
}  // namespace

TEST_CASE(
    "fuzz: on every shipped world, Bullet's free and blocked moves agree with the exact "
    "geometry, and the depth within a voxel",
    "[sim][crosscheck]") {
  const auto files = shippedWorlds();
  REQUIRE(files.size() >= 6);
  for (const auto& file : files) {
    const Simulator sim(fsd::worlds::loadWorld(file));
    const FuzzConfig config = ciConfig(true);
    long long last = 0;
    const FuzzReport r = fuzzWorld(sim, config, [&](long long done, long long total) {
      CHECK(done > last);
      CHECK(total == config.moves);
      last = done;
    });
    INFO(file << ": " << fuzzReportText(r));
    // The long job prints its reports.
    if (std::getenv("FSDVLN_FUZZ_MOVES")) {
      std::cout << std::filesystem::path(file).filename().string() << ": " << fuzzReportText(r)
                << std::flush;
    }
    CHECK(last == config.moves);
    CHECK(r.moves == config.moves);
    CHECK(r.free + r.blocked == r.moves);
    checkShipped(r);
    // The fuzz looks where trouble is: many moves end near a surface, some are blocked.
    CHECK(r.near >= config.moves * 4 / 10);
    CHECK(r.blocked >= config.moves / 20);
    CHECK(r.images == config.moves / config.depth_every);
    CHECK(r.rays >= r.images * 32 * 32 * 999 / 1000);  // the grazing rules are off
  }
}

TEST_CASE(
    "fuzz: no disagreement of any kind on the shipped worlds with another seed (the fixed "
    "issues: sweeps past cylinders, contact points on cylinders, phantom depth hits)",
    "[sim][crosscheck]") {
  for (const auto& file : shippedWorlds()) {
    const Simulator sim(fsd::worlds::loadWorld(file));
    const FuzzReport r = fuzzWorld(sim, ciConfig(false, 2));
    INFO(file << ": " << fuzzReportText(r));
    checkShipped(r);
  }
}

TEST_CASE("fuzz: the same seed gives the same report", "[sim][crosscheck]") {
  const Simulator sim(fsd::test::testCity());
  FuzzConfig config;
  config.moves = 200;
  config.seed = 9;
  FuzzReport a = fuzzWorld(sim, config), b = fuzzWorld(sim, config);
  a.wall_time_s = b.wall_time_s = 0;
  CHECK(fuzzReportText(a) == fuzzReportText(b));
  config.seed = 10;
  FuzzReport c = fuzzWorld(sim, config);
  c.wall_time_s = 0;
  CHECK(fuzzReportText(a) != fuzzReportText(c));
}

TEST_CASE("fuzz: a shifted geometry gives disagreements of each kind, with the geometry",
          "[sim][crosscheck]") {
  const Simulator sim(fsd::worlds::loadWorld(fsd::test::exampleWorld("demo")));
  FuzzConfig config;
  config.moves = 300;
  const FuzzReport r = fuzzWorld(sim, shifted(sim.primitives(), {0.6, 0, 0}), config);
  INFO(fuzzReportText(r, 40));
  CHECK(r.disagreement_count > 10);
  CHECK(anyOfKind(r, "free_too_close"));
  CHECK(anyOfKind(r, "flown_too_close"));
  CHECK(anyOfKind(r, "blocked_no_touch"));
  CHECK(anyOfKind(r, "contact_off_surface"));
  CHECK(anyOfKind(r, "depth"));
  REQUIRE_FALSE(r.disagreements.empty());
  for (const auto& d : r.disagreements) {
    if (d.kind == "depth") {
      CHECK(d.what.find("pose (") == 0);
      CHECK(d.what.find("pixels off; worst pixel (") != std::string::npos);
    } else {
      CHECK(d.what.find("move (") == 0);
    }
    CHECK(d.what.find('\n') == std::string::npos);
  }
  // A report keeps at most max_reported lines but counts them all.
  config.max_reported = 3;
  const FuzzReport few = fuzzWorld(sim, shifted(sim.primitives(), {0.6, 0, 0}), config);
  CHECK(few.disagreements.size() == 3);
  CHECK(few.disagreement_count == r.disagreement_count);
  CHECK(fuzzReportText(few).find("more)") != std::string::npos);
}

TEST_CASE("cross-check: crafted moves past a wall moved nearer or farther", "[sim][crosscheck]") {
  // testCity's wall spans x 10..10.3, y -10..10, z 0..30; the UAV's radius is 0.5 m.
  const Simulator sim(fsd::test::testCity());
  const FuzzConfig config;
  FuzzReport clean;
  const CrossCheck same(sim, config);
  CHECK(same.move({0, 0, 10}, {9.4, 0, 10}, clean).free);
  CHECK_FALSE(same.move({0, 0, 10}, {12, 0, 10}, clean).free);
  CHECK_FALSE(same.move({0, 5, 3}, {0, 5, -1}, clean).free);  // the ground
  CHECK(clean.disagreement_count == 0);
  CHECK(clean.free == 1);
  CHECK(clean.blocked == 2);

  // The exact wall 0.2 m nearer (its face at x 9.8): the free move to x 9.4 ends 0.4 m from it.
  std::vector<fsd::worlds::Primitive> nearer = sim.primitives(), farther = sim.primitives();
  nearer[0].center.x -= 0.2;
  farther[0].center.x += 0.3;
  FuzzReport a;
  CHECK(CrossCheck(sim, nearer, config).move({0, 0, 10}, {9.4, 0, 10}, a).free);
  REQUIRE(a.disagreements.size() == 1);
  CHECK(a.disagreements[0].kind == "free_too_close");
  INFO(a.disagreements[0].what);
  CHECK(a.disagreements[0].what.find("exact distance 0.400000") != std::string::npos);
  CHECK(a.disagreements[0].what.find("box body of building \"wall\" (#0)") != std::string::npos);

  // The exact wall 0.3 m farther: Bullet stops the UAV where nothing is.
  FuzzReport b;
  CHECK_FALSE(CrossCheck(sim, farther, config).move({0, 0, 10}, {12, 0, 10}, b).free);
  REQUIRE(b.disagreements.size() == 1);
  CHECK(b.disagreements[0].kind == "blocked_no_touch");
  CHECK(b.disagreements[0].what.find("\"wall\"") != std::string::npos);

  // A tolerance per primitive: Bullet's rounded box corners, a cone's 24-gon.
  const CrossCheck strict(sim, [] {
    FuzzConfig c;
    c.bullet_allowances = false;
    return c;
  }());
  CHECK(strict.toleranceOf(sim.primitives()[0]) == Approx(config.move_tol_m));
  CHECK(same.toleranceOf(sim.primitives()[0]) ==
        Approx(config.move_tol_m + (std::sqrt(3.0) - 1) * kBulletConvexMargin));
  fsd::worlds::Primitive cone;
  cone.kind = fsd::worlds::PrimitiveKind::Frustum;
  cone.round = true;
  cone.bottom_radius = 10;
  cone.height = 5;
  CHECK(same.toleranceOf(cone) ==
        Approx(config.move_tol_m + 10 * (1 - std::cos(fsd::worlds::kPi / kBulletHullSegments))));
  CHECK(strict.toleranceOf(cone) == Approx(config.move_tol_m));
}

TEST_CASE("fuzz: a configuration out of range is refused, naming the field", "[sim][crosscheck]") {
  const Simulator sim(fsd::test::testCity());
  FuzzConfig config;
  CHECK_FALSE(findProblem(config));
  config.near_fraction = 1.5;
  REQUIRE(findProblem(config));
  CHECK(findProblem(config)->field == "near_fraction");
  CHECK_THROWS_WITH(fuzzWorld(sim, config), Catch::Contains("fuzz: near_fraction: expected"));
  config = {};
  config.depth_grazing_deg = -1;
  CHECK_THROWS_WITH(CrossCheck(sim, config), Catch::Contains("depth_grazing_deg"));
}

TEST_CASE("cross-check: a depth image against a block moved back", "[sim][crosscheck]") {
  const Simulator sim(fsd::test::testCity());
  std::vector<fsd::worlds::Primitive> moved = sim.primitives();
  moved[1].center.x += 3;  // the block's face from x 40 to 43
  const FuzzConfig config;
  fsd::worlds::CameraConfig camera{16, 16};
  camera.pitch_deg = 0;
  camera.fov_deg = 20;  // every pixel on the block's face
  const fsd::worlds::Pose pose{{30, 0, 10}, 0};
  FuzzReport same, off;
  CrossCheck(sim, config).depth(pose, camera, same);
  CrossCheck(sim, moved, config).depth(pose, camera, off);
  INFO(fuzzReportText(off));
  CHECK(same.disagreement_count == 0);
  CHECK(same.rays + same.grazing == 256);
  CHECK(same.max_depth_error_m < 1e-3);
  REQUIRE(off.disagreement_count == 1);
  CHECK(off.disagreements[0].kind == "depth");
  CHECK(off.disagreements[0].what.find("simulated 10.0000") != std::string::npos);
  CHECK(off.disagreements[0].what.find("exact 13.0000") != std::string::npos);
  CHECK(off.max_depth_error_m == Approx(3).margin(1e-3));
}
