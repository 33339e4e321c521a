#include <catch2/catch.hpp>

#include "worlds/describe.h"

using namespace fsd::worlds;

namespace {
Building make(Shape shape, Color color, double height, Windows w = Windows::None) {
  Building b;
  b.id = "x";
  b.shape = shape;
  b.color = color;
  b.rgb = colorRgb(color);
  b.size = {10, 10};
  b.height = height;
  b.windows = w;
  b.roof = defaultRoof(shape);
  return b;
}
}  // namespace

TEST_CASE("a building describes itself the way instructions name it", "[describe]") {
  CHECK(describe(make(Shape::Pagoda, Color::Grey, 50, Windows::Louvered)) ==
        "the tall grey pagoda-shaped building with louvered windows");
  CHECK(describe(make(Shape::Box, Color::Grey, 30, Windows::Grid)) ==
        "the grey building with many black windows");
  CHECK(describe(make(Shape::Cylinder, Color::Red, 45)) == "the tall red cylindrical tower");
  CHECK(describe(make(Shape::Cylinder, Color::White, 8)) == "the low white cylindrical building");
  CHECK(describe(make(Shape::Dome, Color::Green, 20, Windows::Fan)) ==
        "the green domed building with fan-shaped windows");
  CHECK(describe(make(Shape::LShape, Color::Orange, 20, Windows::Ribbon)) ==
        "the orange L-shaped building with ribbon windows");
  CHECK(describe(make(Shape::Tiered, Color::White, 90, Windows::Glass)) ==
        "the very tall white tiered tower with a glass facade");
  CHECK(describe(make(Shape::House, Color::Pink, 8)) == "the pink house");
  CHECK(describe(make(Shape::Tree, Color::Green, 10)) == "the green tree");
}

TEST_CASE("spires, names and tags change the phrase", "[describe]") {
  Building b = make(Shape::Box, Color::Blue, 70, Windows::Glass);
  b.roof = Roof::Spire;
  CHECK(describe(b) == "the tall blue building with a spire and a glass facade");
  Building c = make(Shape::Cylinder, Color::Brown, 40);
  c.name = "Chimney";
  CHECK(describe(c) == "the tall brown chimney");
  Building t = make(Shape::Cylinder, Color::White, 12);
  t.tags = {"tank", "landmark"};
  CHECK(describe(t) == "the low white tank");
}

TEST_CASE("height classes have documented edges", "[describe]") {
  CHECK(heightClass(14.9) == HeightClass::Low);
  CHECK(heightClass(15) == HeightClass::Mid);
  CHECK(heightClass(40) == HeightClass::Tall);
  CHECK(heightClass(80) == HeightClass::VeryTall);
}
