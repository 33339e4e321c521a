#include "worlds/words.h"

#include <limits>

namespace fsd::worlds {
namespace {

template <typename E, std::size_t N>
std::optional<E> parseFrom(const std::array<E, N>& all, std::string_view word) {
  for (E e : all) {
    if (toString(e) == word) return e;
  }
  return std::nullopt;
}

template <typename E, std::size_t N>
std::string joinWords(const std::array<E, N>& all) {
  std::string out;
  for (E e : all) {
    if (!out.empty()) out += ", ";
    out += toString(e);
  }
  return out;
}

}  // namespace

std::string_view toString(Shape s) {
  switch (s) {
    case Shape::Box: return "box";
    case Shape::Cylinder: return "cylinder";
    case Shape::Tiered: return "tiered";
    case Shape::Pagoda: return "pagoda";
    case Shape::LShape: return "lshape";
    case Shape::Dome: return "dome";
    case Shape::House: return "house";
    case Shape::Tree: return "tree";
  }
  return "box";
}

std::string_view toString(Color c) {
  switch (c) {
    case Color::White: return "white";
    case Color::Grey: return "grey";
    case Color::Black: return "black";
    case Color::Red: return "red";
    case Color::Orange: return "orange";
    case Color::Yellow: return "yellow";
    case Color::Green: return "green";
    case Color::Blue: return "blue";
    case Color::Brown: return "brown";
    case Color::Beige: return "beige";
    case Color::Pink: return "pink";
    case Color::Purple: return "purple";
  }
  return "grey";
}

std::string_view toString(Windows w) {
  switch (w) {
    case Windows::None: return "none";
    case Windows::Grid: return "grid";
    case Windows::Louvered: return "louvered";
    case Windows::Fan: return "fan";
    case Windows::Ribbon: return "ribbon";
    case Windows::Glass: return "glass";
  }
  return "none";
}

std::string_view toString(Roof r) {
  switch (r) {
    case Roof::Flat: return "flat";
    case Roof::Pitched: return "pitched";
    case Roof::Flared: return "flared";
    case Roof::Dome: return "dome";
    case Roof::Spire: return "spire";
  }
  return "flat";
}

std::string_view toString(Style s) {
  switch (s) {
    case Style::Downtown: return "downtown";
    case Style::Industrial: return "industrial";
    case Style::Park: return "park";
    case Style::Village: return "village";
    case Style::Harbor: return "harbor";
  }
  return "downtown";
}

std::optional<Shape> parseShape(std::string_view w) {
  return parseFrom(kAllShapes, w);
}
std::optional<Color> parseColor(std::string_view w) {
  if (w == "gray") return Color::Grey;
  return parseFrom(kAllColors, w);
}
std::optional<Windows> parseWindows(std::string_view w) {
  return parseFrom(kAllWindows, w);
}
std::optional<Roof> parseRoof(std::string_view w) {
  return parseFrom(kAllRoofs, w);
}
std::optional<Style> parseStyle(std::string_view w) {
  return parseFrom(kAllStyles, w);
}

std::string shapeWords() {
  return joinWords(kAllShapes);
}
std::string colorWords() {
  return joinWords(kAllColors) + " (or gray)";
}
std::string windowWords() {
  return joinWords(kAllWindows);
}
std::string roofWords() {
  return joinWords(kAllRoofs);
}
std::string styleWords() {
  return joinWords(kAllStyles);
}

Rgb colorRgb(Color c) {
  switch (c) {
    case Color::White: return {236, 236, 232};
    case Color::Grey: return {128, 128, 128};
    case Color::Black: return {32, 32, 36};
    case Color::Red: return {196, 40, 36};
    case Color::Orange: return {232, 128, 32};
    case Color::Yellow: return {232, 208, 48};
    case Color::Green: return {56, 140, 60};
    case Color::Blue: return {44, 88, 184};
    case Color::Brown: return {120, 76, 40};
    case Color::Beige: return {216, 196, 156};
    case Color::Pink: return {232, 140, 176};
    case Color::Purple: return {120, 60, 150};
  }
  return {128, 128, 128};
}

Color nearestColor(Rgb rgb) {
  Color best = Color::Grey;
  long bestD = std::numeric_limits<long>::max();
  for (Color c : kAllColors) {
    const Rgb ref = colorRgb(c);
    const long dr = long(rgb.r) - ref.r, dg = long(rgb.g) - ref.g, db = long(rgb.b) - ref.b;
    const long d = dr * dr + dg * dg + db * db;
    if (d < bestD) {
      bestD = d;
      best = c;
    }
  }
  return best;
}

std::optional<Roof> defaultRoof(Shape s) {
  switch (s) {
    case Shape::Pagoda: return Roof::Flared;
    case Shape::Dome: return Roof::Dome;
    case Shape::House: return Roof::Pitched;
    case Shape::Tree: return std::nullopt;
    default: return Roof::Flat;
  }
}

bool roofAllowed(Shape s, Roof r) {
  switch (s) {
    case Shape::Box:
    case Shape::Cylinder:
    case Shape::Tiered:
    case Shape::LShape: return r == Roof::Flat || r == Roof::Spire;
    case Shape::Pagoda: return r == Roof::Flared;
    case Shape::Dome: return r == Roof::Dome;
    case Shape::House: return r == Roof::Pitched;
    case Shape::Tree: return false;
  }
  return false;
}

std::string allowedRoofWords(Shape s) {
  std::string out;
  for (Roof r : kAllRoofs) {
    if (!roofAllowed(s, r)) continue;
    if (!out.empty()) out += " or ";
    out += toString(r);
  }
  return out.empty() ? std::string("no roof") : out;
}

}  // namespace fsd::worlds
