// The world limits (worlds/world.h): sizes, coordinates and counts that nothing built from a
// world can afford are refused with the limit in the message, and the overlap check stays
// near-linear however the buildings are laid out.
#include <catch2/catch.hpp>
#include <string>

#include "bounded_run.h"
#include "core/error.h"
#include "world_text.h"
#include "worlds/generator.h"
#include "worlds/world_json.h"

using namespace fsd::worlds;

namespace {

using fsd::test::errorOf;
using fsd::test::worldWith;

std::string box(const std::string& id, double x, double y, double w, double d, double h) {
  return R"({"id": ")" + id + R"(", "shape": "box", "center": [)" + std::to_string(x) + ", " +
         std::to_string(y) + "], \"size\": [" + std::to_string(w) + ", " + std::to_string(d) +
         "], \"height\": " + std::to_string(h) + "}";
}

}  // namespace

TEST_CASE("a building larger than the world limit is refused, naming the limit", "[world_limits]") {
  // A 10 km building: its octree at 1 m alone would be 2e8 voxels.
  CHECK(errorOf(worldWith(box("a", 0, 0, 10000, 10000, 100))) ==
        "w.json: /buildings/0/size/0: expected a size from 0 to 2000 metres (exclusive of 0)"
        ", got 10000.0");
  CHECK(errorOf(worldWith(box("a", 0, 0, 10, 10, 10000))) ==
        "w.json: /buildings/0/height: expected a height from 0 to 2000 metres (exclusive of 0)"
        ", got 10000.0");
  CHECK(errorOf(worldWith(box("a", 0, 0, 10, 10, 20),
                          R"("streets": [{"from": [0, 20], "to": [9, 20], "width": 2001}], )"))
            .find("/streets/0/width: expected a width from 0 to 2000 metres") != std::string::npos);
  // At the limit is fine.
  const World w = parseWorld(worldWith(box("a", 0, 0, 2000, 2000, 2000)), "w.json");
  CHECK(w.buildings[0].size.x == 2000);
}

TEST_CASE("buildings thousands of kilometres apart are refused", "[world_limits]") {
  // Each is valid, but floats (Bullet, OctoMap) are 0.25 m apart out there and the octree's
  // keys do not reach.
  CHECK(errorOf(worldWith(box("a", 0, 0, 10, 10, 20) + "," + box("b", 3e6, 0, 10, 10, 20))) ==
        "w.json: /buildings/1: expected a footprint within 16000 metres of the origin on x and y "
        "(the world limit), got x [2999995.0, 3000005.0], y [-5.0, 5.0]");
  // Just inside on both sides.
  const World w = parseWorld(
      worldWith(box("a", -15995, -15995, 10, 10, 20) + "," + box("b", 15995, 15995, 10, 10, 20)),
      "w.json");
  // The default bounds' 100 m margin stops at the limit.
  CHECK(w.bounds.min.x == -16000);
  CHECK(w.bounds.max.y == 16000);
}

TEST_CASE("bounds and streets beyond the world limit are refused", "[world_limits]") {
  CHECK(errorOf(worldWith(box("a", 0, 0, 10, 10, 20),
                          R"("bounds": {"min": [-50, -50, 0], "max": [1e6, 50, 100]}, )")) ==
        "w.json: /bounds/max/0: expected a coordinate from -16000 to 16000 metres (the world "
        "limit), got 1000000.0");
  CHECK(errorOf(worldWith(box("a", 0, 0, 10, 10, 20),
                          R"("bounds": {"min": [-50, -50, -20000], "max": [50, 50, 100]}, )")) ==
        "w.json: /bounds/min/2: expected a coordinate from -16000 to 16000 metres (the world "
        "limit), got -20000");
  CHECK(errorOf(worldWith(box("a", 0, 0, 10, 10, 20),
                          R"("streets": [{"from": [0, 20], "to": [-5e7, 20], "width": 12}], )")) ==
        "w.json: /streets/0/to/0: expected a coordinate from -16000 to 16000 metres (the world "
        "limit), got -50000000.0");
}

TEST_CASE("more buildings than the limit are refused before any is read", "[world_limits]") {
  // Not even objects: the count is checked first. (Arrays, because core's JSON parser takes
  // quadratic time over a long array of objects.)
  std::string many;
  for (std::size_t i = 0; i <= kMaxBuildings; ++i) many += i ? ",[]" : "[]";
  CHECK(errorOf(worldWith(many)) ==
        "w.json: /buildings: expected at most 100000 buildings (the world limit), got 100001");
  World w;
  w.buildings.resize(kMaxBuildings + 1);
  CHECK_THROWS_WITH(validateWorld(w, "code"),
                    "code: /buildings: expected at most 100000 buildings (the world limit), got "
                    "100001");
}

TEST_CASE("the overlap check is near-linear: 100,000 buildings in a column", "[world_limits]") {
  // All in one column of x, the layout that made the old sort-and-sweep on x test every pair
  // (11 s here; 47 s for 200,000).
  World w;
  w.buildings.resize(kMaxBuildings);
  for (std::size_t i = 0; i < w.buildings.size(); ++i) {
    Building& b = w.buildings[i];
    b.id = "b" + std::to_string(i);
    b.center = {0, -16000 + 0.32 * static_cast<double>(i) + 0.16};
    b.size = {1, 0.3};
    b.height = 5;
  }
  w.bounds = defaultBounds(w.buildings);
  const auto run = fsd::test::runBounded(
      [&] {
        validateWorld(w, "column");
        w.buildings.back().center.y -= 0.2;  // into its neighbour
        try {
          validateWorld(w, "column");
        } catch (const fsd::Error& e) {
          return std::string(e.what());
        }
        return std::string("accepted an overlap");
      },
      5);
  INFO(run.how);
  REQUIRE(run.finished);
  CHECK(run.output ==
        "column: /buildings/99999: expected a footprint clear of every other building, got one "
        "overlapping /buildings/99998 (\"b99998\")");
}

TEST_CASE("an overlap is reported for the first building that has one, against the lowest",
          "[world_limits]") {
  // Building 2 overlaps 1 and 0; 1 and 0 are clear of each other.
  CHECK(errorOf(worldWith(box("a", 0, 0, 10, 10, 20) + "," + box("b", 12, 0, 10, 10, 20) + "," +
                          box("c", 6, 0, 10, 10, 20))) ==
        "w.json: /buildings/2: expected a footprint clear of every other building, got one "
        "overlapping /buildings/0 (\"a\")");
}

TEST_CASE("the largest generated cities are within every world limit", "[world_limits]") {
  for (Style style : {Style::Downtown, Style::Harbor}) {
    GeneratorConfig c;
    c.style = style;
    c.seed = 3;
    c.size_m = 3000;
    const World w = generateWorld(c);
    CHECK(w.buildings.size() < kMaxBuildings / 10);
    CHECK_NOTHROW(parseWorld(worldToJson(w), "generated"));
  }
}
