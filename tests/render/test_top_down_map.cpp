// The top-down map, without GL: where things land, their colours, the overlays.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "render/top_down_map.h"
#include "worlds/world_json.h"

using namespace fsd;

namespace {

worlds::World twoBuildings() {
  return worlds::parseWorld(R"({"schema": "fsdvln.world/1",
      "bounds": {"min": [-100, -50, 0], "max": [100, 50, 150]},
      "streets": [{"from": [-100, 0], "to": [100, 0], "width": 10}],
      "buildings": [
        {"id": "east", "shape": "box", "center": [60, 25], "size": [20, 20], "height": 30,
         "color": "red"},
        {"id": "west", "shape": "cylinder", "center": [-60, -25], "size": [16, 16], "height": 20,
         "color": "blue", "tags": ["landmark"], "name": "Blue Tower"}]})",
                            "t.json");
}

cv::Vec3b at(const cv::Mat& img, cv::Point2d p) {
  return img.at<cv::Vec3b>(static_cast<int>(p.y), static_cast<int>(p.x));
}

}  // namespace

TEST_CASE("the map keeps the bounds' aspect, north up and east right", "[render]") {
  render::MapConfig config;
  config.size_px = 420;
  config.margin_px = 10;
  const render::TopDownMap map(twoBuildings(), config);
  CHECK(map.size().width == 420);
  CHECK(map.size().height == 400 / 2 + 20);
  CHECK(map.pixelsPerMetre() == Approx(2.0));
  const cv::Point2d ne = map.toPixel({100, 50}), sw = map.toPixel({-100, -50});
  CHECK(ne.x == Approx(410));
  CHECK(ne.y == Approx(10));
  CHECK(sw.x == Approx(10));
  CHECK(sw.y == Approx(210));
}

TEST_CASE("footprints and streets are drawn in their colours", "[render]") {
  render::MapConfig config;
  config.size_px = 420;
  config.labels = false;
  const render::TopDownMap map(twoBuildings(), config);
  const cv::Mat img = map.draw();
  REQUIRE(img.type() == CV_8UC3);
  const cv::Vec3b east = at(img, map.toPixel({60, 25}));
  CHECK(east == cv::Vec3b(196, 40, 36));  // red, RGB order
  const cv::Vec3b west = at(img, map.toPixel({-60, -25}));
  CHECK(west == cv::Vec3b(44, 88, 184));  // blue
  const cv::Vec3b street = at(img, map.toPixel({0, 0}));
  const cv::Vec3b ground = at(img, map.toPixel({0, 30}));
  CHECK(street != ground);
  CHECK(street[0] < ground[0]);  // asphalt is darker than the ground
}

TEST_CASE("landmark labels, scale bar and north arrow are switchable", "[render]") {
  render::MapConfig with;
  with.size_px = 420;
  render::MapConfig without = with;
  without.labels = false;
  without.scale_bar = false;
  without.north_arrow = false;
  const cv::Mat a = render::TopDownMap(twoBuildings(), with).draw();
  const cv::Mat b = render::TopDownMap(twoBuildings(), without).draw();
  // The label sits on the landmark; the plain footprint has no text on it.
  const render::TopDownMap probe(twoBuildings(), with);
  const cv::Point2d c = probe.toPixel({-60, -25});
  const cv::Rect around(static_cast<int>(c.x) - 30, static_cast<int>(c.y) - 8, 60, 16);
  CHECK(cv::norm(a(around), b(around), cv::NORM_L1) > 0);
  const cv::Point2d e = probe.toPixel({60, 25});
  const cv::Rect east(static_cast<int>(e.x) - 5, static_cast<int>(e.y) - 5, 10, 10);
  CHECK(cv::norm(a(east), b(east), cv::NORM_L1) == 0);
}

TEST_CASE("overlays: paths, start, goal with its success circle, collisions", "[render]") {
  render::MapConfig config;
  config.size_px = 420;
  config.labels = false;
  const render::TopDownMap map(twoBuildings(), config);
  const cv::Mat plain = map.draw();
  render::MapOverlay o;
  o.executed_path = {{-80, 30}, {-20, 30}};
  o.reference_path = {{-80, -40}, {80, -40}};
  o.start = worlds::Vec2{-80, 30};
  o.start_yaw = 0;
  o.goal = worlds::Vec2{20, 20};
  o.goal_radius_m = 10;
  o.collisions = {{40, -20}};
  const cv::Mat img = map.draw(o);
  CHECK(cv::norm(plain, map.draw(), cv::NORM_INF) == 0);  // the base is not changed by drawing
  const cv::Vec3b executed = at(img, map.toPixel({-50, 30}));
  CHECK(executed[2] > executed[0] + 80);                    // blue
  const cv::Vec3b circle = at(img, map.toPixel({30, 20}));  // on the success circle
  CHECK(circle[0] > circle[1] + 80);                        // red
  const cv::Vec3b inside = at(img, map.toPixel({25, 20}));
  CHECK(inside == at(plain, map.toPixel({25, 20})));  // the circle is an outline
  const cv::Vec3b start = at(img, map.toPixel({-80, 30}));
  CHECK((start[0] > 200 && start[1] > 150 && start[2] < 100));  // yellow
  CHECK(at(img, map.toPixel({40, -20})) != at(plain, map.toPixel({40, -20})));
  // The reference path is dashed: some of it is drawn, some not.
  int drawn = 0, gaps = 0;
  for (double x = -70; x < 70; x += 1) {
    (at(img, map.toPixel({x, -40})) != at(plain, map.toPixel({x, -40})) ? drawn : gaps)++;
  }
  CHECK(drawn > 20);
  CHECK(gaps > 20);
}

TEST_CASE("the scale bar takes a round length", "[render]") {
  CHECK(render::niceLength(130) == Approx(100));
  CHECK(render::niceLength(270) == Approx(200));
  CHECK(render::niceLength(64) == Approx(50));
  CHECK(render::niceLength(5) == Approx(5));
}

TEST_CASE("a map of an unusable size is refused", "[render]") {
  render::MapConfig config;
  config.size_px = 10;
  CHECK_THROWS_AS(render::TopDownMap(twoBuildings(), config), Error);
}
