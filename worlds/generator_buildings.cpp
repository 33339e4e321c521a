#include "worlds/detail/generator_buildings.h"

#include <algorithm>

namespace fsd::worlds::gen {

Building makeBox(Vec2 c, double w, double d, double h, double yaw_deg) {
  Building b;
  b.shape = Shape::Box;
  b.center = c;
  b.size = {w, d};
  b.height = h;
  b.yaw_deg = yaw_deg;
  b.roof = Roof::Flat;
  return b;
}

Building makeRound(Shape shape, Vec2 c, double diameter, double h) {
  Building b;
  b.shape = shape;
  b.center = c;
  b.size = {diameter, diameter};
  b.height = h;
  b.roof = defaultRoof(shape);
  return b;
}

void paint(Building& b, Color c, Rng& rng) {
  b.color = c;
  const Rgb base = colorRgb(c);
  auto jitter = [&](std::uint8_t v) {
    return static_cast<std::uint8_t>(
        std::clamp(static_cast<int>(v) + rng.integerIfRange(-10, 10), 0, 255));
  };
  const Rgb varied{jitter(base.r), jitter(base.g), jitter(base.b)};
  // The word and the rgb should tell the same story to a reader and to the renderer.
  b.rgb = nearestColor(varied) == c ? varied : base;
}

void addSpire(Building& b, double fraction) {
  b.roof = Roof::Spire;
  b.roof_height = fraction * b.height;
}

}  // namespace fsd::worlds::gen
