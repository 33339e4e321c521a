#include <catch2/catch.hpp>

#include "worlds/words.h"

using namespace fsd::worlds;

TEST_CASE("every word table entry round-trips through its spelling", "[words]") {
  for (Shape s : kAllShapes) CHECK(parseShape(std::string(toString(s))) == s);
  for (Color c : kAllColors) CHECK(parseColor(std::string(toString(c))) == c);
  for (Windows w : kAllWindows) CHECK(parseWindows(std::string(toString(w))) == w);
  for (Roof r : kAllRoofs) CHECK(parseRoof(std::string(toString(r))) == r);
  for (Style s : kAllStyles) CHECK(parseStyle(std::string(toString(s))) == s);
}

TEST_CASE("the file spellings are the ones DESIGN.md fixes", "[words]") {
  CHECK(shapeWords() == "box, cylinder, tiered, pagoda, lshape, dome, house, tree");
  CHECK(windowWords() == "none, grid, louvered, fan, ribbon, glass");
  CHECK(roofWords() == "flat, pitched, flared, dome, spire");
  CHECK(styleWords() == "downtown, industrial, park, village, harbor");
  CHECK(
      colorWords() ==
      "white, grey, black, red, orange, yellow, green, blue, brown, beige, pink, purple (or gray)");
}

TEST_CASE("gray is accepted for grey, and nothing else is guessed", "[words]") {
  CHECK(parseColor("gray") == Color::Grey);
  CHECK_FALSE(parseColor("Grey"));
  CHECK_FALSE(parseColor("colour"));
  CHECK_FALSE(parseShape("Box"));
  CHECK_FALSE(parseShape("l-shape"));
  CHECK_FALSE(parseWindows(""));
}

TEST_CASE("each colour's rgb is nearest to its own word", "[words]") {
  for (Color c : kAllColors) CHECK(nearestColor(colorRgb(c)) == c);
  CHECK(nearestColor({250, 10, 10}) == Color::Red);
  CHECK(nearestColor({100, 100, 110}) == Color::Grey);
}

TEST_CASE("roofs: each shape has its default and refuses the others", "[words]") {
  CHECK(defaultRoof(Shape::Box) == Roof::Flat);
  CHECK(defaultRoof(Shape::Pagoda) == Roof::Flared);
  CHECK(defaultRoof(Shape::Dome) == Roof::Dome);
  CHECK(defaultRoof(Shape::House) == Roof::Pitched);
  CHECK_FALSE(defaultRoof(Shape::Tree));
  CHECK(roofAllowed(Shape::Box, Roof::Spire));
  CHECK(roofAllowed(Shape::Cylinder, Roof::Spire));
  CHECK_FALSE(roofAllowed(Shape::Box, Roof::Dome));
  CHECK_FALSE(roofAllowed(Shape::Tree, Roof::Flat));
  for (Shape s : kAllShapes) {
    if (defaultRoof(s)) CHECK(roofAllowed(s, *defaultRoof(s)));
  }
}
