#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "support/support.h"
#include "world_text.h"
#include "worlds/world_json.h"

using namespace fsd::worlds;

namespace {

// Tests splice bad pieces into a small valid world (worldWith).
using fsd::test::errorOf;
using fsd::test::worldWith;

const std::string kBox =
    R"({"id": "a", "shape": "box", "center": [0, 0], "size": [10, 20], "height": 30})";

struct CapturedWarnings {
  std::vector<std::string> lines;
  fsd::WarningSink previous;
  CapturedWarnings() {
    previous = fsd::setWarningSink([this](const std::string& m) { lines.push_back(m); });
  }
  ~CapturedWarnings() { fsd::setWarningSink(previous); }
};

}  // namespace

TEST_CASE("a valid world loads with every field and default", "[world_json]") {
  const World w = parseWorld(worldWith(kBox + R"(,
    {"id": "p", "shape": "pagoda", "center": [40, 0], "size": [12, 12], "height": 25,
     "tiers": 4, "color": "gray", "windows": "louvered", "tags": ["landmark"], "name": "temple"},
    {"id": "h", "shape": "house", "center": [-40, 0], "size": [10, 8], "height": 9,
     "rgb": [250, 20, 20]},
    {"id": "l", "shape": "lshape", "center": [0, 60], "size": [20, 20], "height": 9,
     "cut": [0.25, 0.5], "yaw_deg": 45, "color": "blue", "rgb": [1, 2, 3]})"),
                             "w.json");
  REQUIRE(w.buildings.size() == 4);
  const Building& a = w.buildings[0];
  CHECK(a.color == Color::Grey);
  CHECK(a.rgb == colorRgb(Color::Grey));
  CHECK(a.windows == Windows::None);
  CHECK(a.roof == Roof::Flat);
  CHECK(a.yaw_deg == 0);
  const Building& p = w.buildings[1];
  CHECK(p.tiers == 4);
  CHECK(p.taper == 0.75);
  CHECK(p.color == Color::Grey);
  CHECK(p.roof == Roof::Flared);
  CHECK(p.isLandmark());
  const Building& h = w.buildings[2];
  CHECK(h.color == Color::Red);  // nearest word to the rgb
  CHECK(h.roof_height == Approx(0.35 * 9));
  const Building& l = w.buildings[3];
  CHECK(l.color == Color::Blue);
  CHECK(l.rgb == Rgb{1, 2, 3});  // both given: both kept
  CHECK(l.cut.x == 0.25);
  // Default bounds: the buildings' extent plus 100 m, z up to max(150, tallest + 50).
  CHECK_FALSE(w.bounds_given);
  CHECK(w.bounds.min.x == Approx(-45 - 100));
  CHECK(w.bounds.max.x == Approx(46 + 100));
  CHECK(w.bounds.min.z == 0);
  CHECK(w.bounds.max.z == 150);
}

TEST_CASE("default bounds reach 50 m above the tallest building", "[world_json]") {
  const World w = parseWorld(
      worldWith(
          R"({"id": "t", "shape": "box", "center": [0, 0], "size": [10, 10], "height": 130})"),
      "w.json");
  CHECK(w.bounds.max.z == 180);
}

TEST_CASE("a round trip keeps every field, unknown ones included, with a warning each",
          "[world_json]") {
  CapturedWarnings warnings;
  const std::string text = worldWith(
      R"({"id": "a", "shape": "box", "center": [0, 0], "size": [10, 20], "height": 30,
          "colour": "red", "note": {"by": "hand"}},
         {"id": "c", "shape": "cylinder", "center": [30, 0], "size": [8, 8], "height": 30,
          "tiers": 3})",
      R"("name": "t", "seed": 7, "style": "park", "licence": "cc0",
         "bounds": {"min": [-50, -50, 0], "max": [50, 50, 100]},
         "streets": [{"from": [-50, 10], "to": [50, 10], "width": 12, "paved": true}], )");
  const World w = parseWorld(text, "w.json");
  REQUIRE(warnings.lines.size() == 5);
  CHECK(warnings.lines[0] == "w.json: /buildings/0/colour: unknown field, kept");
  CHECK(warnings.lines[1] == "w.json: /buildings/0/note: unknown field, kept");
  // A shape parameter on a shape that has no use for it is kept and warned about too.
  CHECK(warnings.lines[2] == "w.json: /buildings/1/tiers: unknown field, kept");
  CHECK(warnings.lines[3] == "w.json: /streets/0/paved: unknown field, kept");
  CHECK(warnings.lines[4] == "w.json: /licence: unknown field, kept");

  const std::string once = worldToJson(w);
  CHECK(once.find("\"colour\":\"red\"") != std::string::npos);
  CHECK(once.find("\"licence\": \"cc0\"") != std::string::npos);
  CHECK(once.find("\"paved\":true") != std::string::npos);
  const World again = parseWorld(once, "w2.json");
  CHECK(worldToJson(again) == once);
  CHECK(again.seed == 7u);
  CHECK(again.style == Style::Park);
  CHECK(again.bounds_given);
  CHECK(again.bounds.max.z == 100);
  CHECK(again.streets.size() == 1);
  CHECK(again.buildings[0].extras.fields.size() == 2);
}

TEST_CASE("the written file is deterministic and starts with its schema", "[world_json]") {
  const World w = parseWorld(worldWith(kBox), "w.json");
  const std::string text = worldToJson(w);
  CHECK(text.rfind("{\n  \"schema\": \"fsdvln.world/1\",\n", 0) == 0);
  CHECK(text == worldToJson(parseWorld(text, "again.json")));
  CHECK(text.back() == '\n');
}

TEST_CASE("bad files: not JSON gives file, line and column", "[world_json][errors]") {
  CHECK(errorOf("{\n  \"schema\": \"fsdvln.world/1\",\n  \"buildings\": [tru]\n}")
            .rfind("w.json:3:20: expected valid JSON", 0) == 0);
  CHECK(errorOf("").rfind("w.json:1:1: expected valid JSON, got the file is empty", 0) == 0);
  CHECK(errorOf("[1, 2]") == "w.json: /: expected an object, got an array of 2 items");
}

TEST_CASE("bad files: schema", "[world_json][errors]") {
  CHECK(errorOf(R"({"buildings": []})") ==
        "w.json: /schema: expected \"fsdvln.world/1\", got nothing (the field is missing)");
  CHECK(errorOf(R"({"schema": "fsdvln.world/2", "buildings": []})") ==
        "w.json: /schema: expected \"fsdvln.world/1\", got \"fsdvln.world/2\"");
}

TEST_CASE("bad files: a missing field is named", "[world_json][errors]") {
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "box", "center": [0, 0], "size": [10, 20]})")) ==
        "w.json: /buildings/0/height: expected a positive number, got nothing (the field is "
        "missing)");
  CHECK(errorOf(R"({"schema": "fsdvln.world/1"})") ==
        "w.json: /buildings: expected an array of buildings, got nothing (the field is missing)");
  CHECK(errorOf(worldWith(R"({"shape": "box", "center": [0, 0], "size": [1, 1], "height": 1})")) ==
        "w.json: /buildings/0/id: expected a non-empty string, got nothing (the field is missing)");
}

TEST_CASE("bad files: a wrong type is named", "[world_json][errors]") {
  CHECK(
      errorOf(worldWith(
          R"({"id": "a", "shape": "box", "center": [0, 0], "size": [10, 20], "height": "30"})")) ==
      "w.json: /buildings/0/height: expected a positive number, got \"30\"");
  CHECK(errorOf(worldWith(
            R"({"id": 5, "shape": "box", "center": [0, 0], "size": [10, 20], "height": 30})")) ==
        "w.json: /buildings/0/id: expected a non-empty string, got 5");
  CHECK(errorOf(worldWith(
            R"({"id": "a", "shape": "box", "center": [0], "size": [10, 20], "height": 30})")) ==
        "w.json: /buildings/0/center: expected an array of 2 numbers, got an array of 1 item");
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "box", "center": [0, "x"], "size": [10, 20],
                               "height": 30})")) ==
        "w.json: /buildings/0/center/1: expected a number, got \"x\"");
  CHECK(errorOf(worldWith(kBox, R"("streets": {}, )")) ==
        "w.json: /streets: expected an array of streets, got an object");
  CHECK(errorOf(worldWith(R"("box")")) == "w.json: /buildings/0: expected an object, got \"box\"");
  CHECK(errorOf(worldWith(kBox, R"("seed": -1, )")) ==
        "w.json: /seed: expected a non-negative integer, got -1");
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "box", "center": [0, 0], "size": [1, 1],
                               "height": 1, "tags": ["ok", 3]})")) ==
        "w.json: /buildings/0/tags/1: expected a non-empty string, got 3");
}

TEST_CASE("bad files: non-finite numbers are refused", "[world_json][errors]") {
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "box", "center": [1e999, 0], "size": [10, 20],)"
                          R"( "height": 30})")) ==
        "w.json:1:83: expected a finite number, got 1e999 (too large to represent)");
  CHECK(errorOf("{\n\"schema\": \"fsdvln.world/1\", \"buildings\": [],\n  \"seed\": -1e999}") ==
        "w.json:3:11: expected a finite number, got -1e999 (too large to represent)");
}

TEST_CASE("bad files: sizes and heights must be positive", "[world_json][errors]") {
  CHECK(errorOf(worldWith(
            R"({"id": "a", "shape": "box", "center": [0, 0], "size": [-10, 20], "height": 30})")) ==
        "w.json: /buildings/0/size/0: expected a size from 0 to 2000 metres (exclusive of 0)"
        ", got -10");
  CHECK(errorOf(worldWith(
            R"({"id": "a", "shape": "box", "center": [0, 0], "size": [10, 20], "height": 0})")) ==
        "w.json: /buildings/0/height: expected a positive number, got 0");
  CHECK(errorOf(worldWith(kBox, R"("streets": [{"from": [0, 0], "to": [9, 0], "width": -2}], )")) ==
        "w.json: /streets/0/width: expected a positive number, got -2");
}

TEST_CASE("bad files: a cylinder with w != d", "[world_json][errors]") {
  CHECK(errorOf(worldWith(R"({"id": "c", "shape": "cylinder", "center": [0, 0], "size": [10, 12],)"
                          R"( "height": 30})")) ==
        "w.json: /buildings/0/size: expected equal width and depth for a cylinder (its diameter "
        "twice), got an array of 2 items");
  CHECK(
      errorOf(
          worldWith(
              R"({"id": "c", "shape": "dome", "center": [0, 0], "size": [10, 12], "height": 30})"))
          .find("/buildings/0/size: expected equal width and depth for a dome") !=
      std::string::npos);
}

TEST_CASE("bad files: duplicate ids", "[world_json][errors]") {
  CHECK(errorOf(worldWith(kBox + "," +
                          R"({"id": "a", "shape": "box", "center": [50, 0], "size": [5, 5],
                              "height": 10})")) ==
        "w.json: /buildings/1/id: expected an id no other building has, got \"a\" (also "
        "/buildings/0/id)");
  CHECK(errorOf(worldWith(R"({"id": "ground", "shape": "box", "center": [0, 0], "size": [5, 5],)"
                          R"( "height": 10})"))
            .find("/buildings/0/id: expected an id other than \"ground\"") != std::string::npos);
}

TEST_CASE("bad files: a building outside the bounds", "[world_json][errors]") {
  const std::string bounds = R"("bounds": {"min": [-20, -20, 0], "max": [20, 20, 100]}, )";
  CHECK_NOTHROW(parseWorld(worldWith(kBox, bounds), "w.json"));  // touches the edge: inside
  CHECK(errorOf(worldWith(
            R"({"id": "a", "shape": "box", "center": [18, 0], "size": [10, 10], "height": 30})",
            bounds)) ==
        "w.json: /buildings/0: expected a footprint inside the bounds x [-20.0, 20.0], y [-20.0, "
        "20.0], got x [13.0, 23.0], y [-5.0, 5.0]");
  // A turned footprint is checked by its corners, not its centre and size.
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "box", "center": [0, 0], "size": [38, 38],
                               "yaw_deg": 45, "height": 30})",
                          bounds))
            .find("/buildings/0: expected a footprint inside the bounds") != std::string::npos);
  CHECK(errorOf(worldWith(
            R"({"id": "a", "shape": "box", "center": [0, 0], "size": [5, 5], "height": 130})",
            bounds)) ==
        "w.json: /buildings/0/height: expected at most the bounds' top (100.0), got 130.0");
  CHECK(errorOf(worldWith(kBox, R"("bounds": {"min": [-20, -20, 0], "max": [20, -30, 100]}, )")) ==
        "w.json: /bounds/max/1: expected a number above min[1] (-20.0), got -30");
}

TEST_CASE("bad files: overlapping footprints", "[world_json][errors]") {
  const std::string other =
      R"({"id": "b", "shape": "cylinder", "center": [9, 0], "size": [10, 10], "height": 10})";
  CHECK(errorOf(worldWith(kBox + "," + other)) ==
        "w.json: /buildings/1: expected a footprint clear of every other building, got one "
        "overlapping /buildings/0 (\"a\")");
  // Touching is not overlapping.
  const std::string touching =
      R"({"id": "b", "shape": "cylinder", "center": [10, 0], "size": [10, 10], "height": 10})";
  CHECK_NOTHROW(parseWorld(worldWith(kBox + "," + touching), "w.json"));
  // An L-shape's removed corner is free ground.
  const std::string ell =
      R"({"id": "l", "shape": "lshape", "center": [0, 0], "size": [20, 20], "height": 10})";
  const std::string inCorner =
      R"({"id": "t", "shape": "tree", "center": [6, 6], "size": [6, 6], "height": 8})";
  CHECK_NOTHROW(parseWorld(worldWith(ell + "," + inCorner), "w.json"));
  const std::string notInCorner =
      R"({"id": "t", "shape": "tree", "center": [-6, 6], "size": [6, 6], "height": 8})";
  CHECK(errorOf(worldWith(ell + "," + notInCorner)).find("overlapping /buildings/0") !=
        std::string::npos);
  // Turned rectangles overlap by their corners.
  const std::string turned = R"({"id": "r", "shape": "box", "center": [9, 12], "size": [12, 2],
                                 "yaw_deg": 45, "height": 10})";
  CHECK(errorOf(worldWith(kBox + "," + turned)).find("overlapping /buildings/0") !=
        std::string::npos);
}

TEST_CASE("bad files: unknown shapes and words list what is allowed", "[world_json][errors]") {
  CHECK(errorOf(worldWith(
            R"({"id": "a", "shape": "cube", "center": [0, 0], "size": [10, 20], "height": 30})")) ==
        "w.json: /buildings/0/shape: expected one of box, cylinder, tiered, pagoda, lshape, dome, "
        "house, tree, got \"cube\"");
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "box", "center": [0, 0], "size": [10, 20],
                               "height": 30, "color": "teal"})")) ==
        "w.json: /buildings/0/color: expected one of white, grey, black, red, orange, yellow, "
        "green, blue, brown, beige, pink, purple (or gray), got \"teal\"");
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "box", "center": [0, 0], "size": [10, 20],
                               "height": 30, "windows": "many"})")) ==
        "w.json: /buildings/0/windows: expected one of none, grid, louvered, fan, ribbon, glass, "
        "got \"many\"");
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "box", "center": [0, 0], "size": [10, 20],
                               "height": 30, "roof": "dome"})")) ==
        "w.json: /buildings/0/roof: expected flat or spire for a box, got \"dome\"");
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "box", "center": [0, 0], "size": [10, 20],
                               "height": 30, "roof": "thatch"})")) ==
        "w.json: /buildings/0/roof: expected one of flat, pitched, flared, dome, spire, got "
        "\"thatch\"");
  CHECK(errorOf(worldWith(kBox, R"("style": "suburb", )")) ==
        "w.json: /style: expected one of downtown, industrial, park, village, harbor, got "
        "\"suburb\"");
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "box", "center": [0, 0], "size": [10, 20],
                               "height": 30, "rgb": [0, 300, 0]})")) ==
        "w.json: /buildings/0/rgb/1: expected an integer from 0 to 255, got 300");
}

TEST_CASE("bad files: shape parameters out of range", "[world_json][errors]") {
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "tiered", "center": [0, 0], "size": [10, 20],
                               "height": 30, "tiers": 1})")) ==
        "w.json: /buildings/0/tiers: expected an integer from 2 to 20, got 1");
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "pagoda", "center": [0, 0], "size": [10, 20],
                               "height": 30, "taper": 1.5})")) ==
        "w.json: /buildings/0/taper: expected a number in (0, 1], got 1.5");
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "lshape", "center": [0, 0], "size": [10, 20],
                               "height": 30, "cut": [0.5, 1]})")) ==
        "w.json: /buildings/0/cut/1: expected a fraction in (0, 1), got 1");
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "house", "center": [0, 0], "size": [10, 20],
                               "height": 8, "roof_height": 8})")) ==
        "w.json: /buildings/0/roof_height: expected a number between 0 and the height (8.0), "
        "exclusive, got 8");
  CHECK(
      errorOf(worldWith(R"({"id": "a", "shape": "dome", "center": [0, 0], "size": [20, 20],
                               "height": 8})")) ==
      "w.json: /buildings/0/height: expected at least the dome's radius (10.0) for a dome, got 8");
  CHECK(errorOf(worldWith(R"({"id": "a", "shape": "tree", "center": [0, 0], "size": [6, 6],
                               "height": 5})")) ==
        "w.json: /buildings/0/height: expected at least the crown's diameter (6.0) for a tree, "
        "got 5");
}

TEST_CASE("loading a file names it, and a missing file is one line", "[world_json][errors]") {
  const std::string path = fsd::test::exampleWorld("demo");
  const World w = loadWorld(path);
  CHECK(w.buildings.size() >= 16);
  try {
    loadWorld("/nonexistent/w.json");
    FAIL("a missing file was accepted");
  } catch (const fsd::Error& e) {
    CHECK(std::string(e.what()) == "/nonexistent/w.json: cannot open: No such file or directory");
  }
}
