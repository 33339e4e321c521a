// The occupancy tree's budget and reach (sim/occupancy.h): a resolution out of range, a tree
// over budget and a building beyond OctoMap's keys are refused with the limit before anything is
// allocated; within the reach every building is in the tree. Cases that the old code ran out of
// memory or time on run bounded (tests/worlds/bounded_run.h).
#include <fcntl.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "../worlds/bounded_run.h"
#include "core/error.h"
#include "sim/occupancy.h"
#include "sim/simulator.h"
#include "sim_test_worlds.h"
#include "support/support.h"
#include "worlds/geometry.h"
#include "worlds/world_json.h"

using namespace fsd::sim;
using fsd::worlds::Vec3;

namespace {

// What building the tree of `world` at `resolution` said, or "built".
std::string octreeError(const fsd::worlds::World& world, double resolution) {
  OccupancyConfig c;
  c.resolution_m = resolution;
  try {
    OccupancyMap map(fsd::worlds::decompose(world), c);
  } catch (const fsd::Error& e) {
    return e.what();
  }
  return "built";
}

std::string simulatorError(const fsd::worlds::World& world, SimulatorConfig c) {
  try {
    Simulator sim(world, c);
  } catch (const fsd::Error& e) {
    return e.what();
  }
  return "built";
}

fsd::worlds::World demo() {
  return fsd::worlds::loadWorld(fsd::test::exampleWorld("demo"));
}

// A 10 m box at the origin and one at x = far, both valid worlds (within the world limit).
fsd::worlds::World twoBoxes(double far) {
  return fsd::test::worldOf(
      R"({"id": "home", "shape": "box", "center": [0, 0], "size": [10, 10], "height": 20},)"
      R"({"id": "far", "shape": "box", "center": [)" +
      std::to_string(far) + R"(, 0], "size": [10, 10], "height": 20})");
}

}  // namespace

TEST_CASE("the octree refuses a resolution outside 1 cm to 10 m", "[sim][budget]") {
  // 1e-300 used to give an empty tree and "0 voxels", silently.
  CHECK(octreeError(demo(), 1e-300) ==
        "octree: resolution_m: expected a number from 0.01 to 10 metres, got 1e-300");
  CHECK(octreeError(demo(), 0) ==
        "octree: resolution_m: expected a number from 0.01 to 10 metres, got 0");
  CHECK(octreeError(demo(), 11) ==
        "octree: resolution_m: expected a number from 0.01 to 10 metres, got 11");
  CHECK(octreeError(demo(), 10) == "built");
}

TEST_CASE("an octree over the voxel budget is refused before it allocates", "[sim][budget]") {
  // The demo world at 1 cm: ~600 M surface voxels, which the old code tried to build.
  const auto run = fsd::test::runBounded([] { return octreeError(demo(), 0.01); }, 20);
  INFO(run.how);
  REQUIRE(run.finished);
  CHECK(run.output ==
        "octree at 0.01 m: expected at most 100 M surface voxels (the octree's budget, ~8 GB), "
        "got an estimated 583 M; use a resolution of at least 0.0242 m");
  // The advice is enough.
  const auto e = estimateOccupancy(fsd::worlds::decompose(demo()), 0.0242);
  CHECK(e.surface_voxels <= kMaxSurfaceVoxels);
}

TEST_CASE("an octree whose ray-walk grid is over budget is refused", "[sim][budget]") {
  // Two small buildings at opposite corners of the world limit: few voxels, but the dense grid
  // over their box would take 443 M cells (2.7 GB).
  const auto world = fsd::test::worldOf(
      R"({"id": "sw", "shape": "box", "center": [-15900, -15900], "size": [10, 10], "height": 20},)"
      R"({"id": "ne", "shape": "box", "center": [15900, 15900], "size": [10, 10], "height": 20})");
  const auto run = fsd::test::runBounded([&] { return simulatorError(world, {}); }, 20);
  INFO(run.how);
  REQUIRE(run.finished);
  CHECK(run.output ==
        "octree at 1 m: expected at most 256 M cells in the ray walk's grid over the buildings' "
        "box (its budget, 1.5 GB), got 443 M; use a resolution of at least 1.21 m, or keep the "
        "buildings closer together");
}

TEST_CASE("a building beyond OctoMap's reach at the resolution is refused, naming it",
          "[sim][budget]") {
  // At 0.25 m the keys reach 8,191.5 m: the box at 15 km used to collide but be missing from the
  // tree, its depth reading "nothing in range".
  const auto world = twoBoxes(15000);
  SimulatorConfig c;
  c.occupancy.resolution_m = 0.25;
  CHECK(simulatorError(world, c) ==
        "octree at 0.25 m: /buildings/1 (\"far\") reaches 15005 m from the origin on x, beyond "
        "the octree's reach of 8191.5 m (OctoMap's 16-bit keys: 32766 voxels each way); use a "
        "resolution of at least 0.458 m, or move the world nearer the origin");
  // Without the world (as `fsdvln world octomap` builds it), by its pointer.
  CHECK(octreeError(world, 0.25).find("octree at 0.25 m: /buildings/1 reaches 15005 m") == 0);
  // The advice is enough, and at 1 m (the default) the whole world limit is within reach.
  CHECK(octreeError(world, 0.458) == "built");
  CHECK(simulatorError(world, {}) == "built");
}

TEST_CASE("a building near the edge of the reach is in the tree: depth sees it", "[sim][budget]") {
  // 8,145-8,155 m: inside the 8,191.5 m of 0.25 m voxels, a few voxels from where keys wrap.
  SimulatorConfig c;
  c.occupancy.resolution_m = 0.25;
  Simulator sim(twoBoxes(8150), c);
  fsd::worlds::CameraConfig cam{32, 32};
  cam.pitch_deg = 0;
  const auto img = sim.castDepthImage({{8120, 0, 10}, 0}, cam);
  CHECK(img.at(16, 16) == Approx(25).margin(0.25));
  CHECK(sim.checkMove({8120, 0, 10}, {8150, 0, 10}).contact->building == "far");
}

TEST_CASE("the voxel estimate follows the build", "[sim][budget]") {
  // Within a few tens of per cent above what the build keeps, so the budget means what it says.
  for (const char* name : {"demo", "village"}) {
    const auto prims =
        fsd::worlds::decompose(fsd::worlds::loadWorld(fsd::test::exampleWorld(name)));
    const OccupancyMap map(prims);
    const auto e = estimateOccupancy(prims, 1);
    INFO(name << ": estimate " << e.surface_voxels << ", leaves " << map.occupiedLeaves());
    CHECK(e.surface_voxels >= static_cast<double>(map.occupiedLeaves()));
    CHECK(e.surface_voxels <= 2.0 * static_cast<double>(map.occupiedLeaves()));
  }
}

TEST_CASE("writing the octree prints nothing and keeps OctoMap's format", "[sim][budget]") {
  const OccupancyMap map(fsd::worlds::decompose(fsd::test::testCity()));
  const fsd::test::TempDir dir("octree");
  const std::string bt = dir / "city.bt", err = dir / "stderr";
  // OctoMap's own writer printed " done." on stderr.
  std::fflush(stderr);
  const int saved = dup(2);
  const int fd = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  REQUIRE(fd >= 0);
  dup2(fd, 2);
  map.writeBinary(bt);
  std::fflush(stderr);
  dup2(saved, 2);
  close(fd);
  close(saved);
  std::ifstream e(err);
  std::stringstream printed;
  printed << e.rdbuf();
  CHECK(printed.str().empty());
  std::ifstream in(bt, std::ios::binary);
  std::stringstream file;
  file << in.rdbuf();
  CHECK(file.str().rfind(
            "# Octomap OcTree binary file\n# (feel free to add / change comments, but leave the "
            "first line as it is!)\n#\nid OcTree\nsize ",
            0) == 0);
  CHECK(file.str().find("\nres 1\ndata\n") != std::string::npos);
}
