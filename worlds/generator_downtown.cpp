// Downtown: dense towers on a street grid, tallest near the centre; boxes, tiered towers,
// cylinders, L-shapes and a few spires with grid, glass or ribbon windows, the odd plaza of trees.
#include <algorithm>
#include <cmath>

#include "worlds/detail/generator_buildings.h"
#include "worlds/detail/generator_landmarks.h"
#include "worlds/detail/generator_streets.h"
#include "worlds/detail/generator_styles.h"

namespace fsd::worlds::gen {
namespace {

Building downtownLandmark(City& city, Vec2 at, double foot) {
  return genericLandmark(
      city, at, foot,
      {Shape::Tiered, Shape::Tiered, Shape::Box, Shape::Cylinder, Shape::LShape, Shape::Dome,
       Shape::Pagoda},
      {Color::Red, Color::Orange, Color::Yellow, Color::Green, Color::Purple, Color::Pink,
       Color::Red, Color::Orange, Color::Yellow, Color::Green, Color::Purple, Color::Pink,
       Color::Blue, Color::White, Color::Black, Color::Brown, Color::Beige, Color::Grey},
      {Windows::Grid, Windows::Glass, Windows::Ribbon, Windows::None}, 60, 170);
}

void plantTrees(City& city, const Rect& lot) {
  Rng& rng = city.rng();
  const int n = rng.integerIfRange(1, 4);
  for (int i = 0; i < n; ++i) {
    const double d = rng.uniform(4, 7);
    const Vec2 at{rng.uniform(lot.x0 + d / 2, lot.x1 - d / 2),
                  rng.uniform(lot.y0 + d / 2, lot.y1 - d / 2)};
    Building t = makeRound(Shape::Tree, at, d, d * rng.uniform(1.3, 1.8));
    paint(t, Color::Green, rng);
    city.place(t);
  }
}

Building tower(City& city, const Rect& lot) {
  Rng& rng = city.rng();
  const Vec2 c = lot.center();
  const double w = lot.width() - rng.uniform(0, 2), d = lot.depth() - rng.uniform(0, 2);
  const double central = std::max(0.0, 1 - norm(c) / city.half());
  const double h = std::clamp((18 + 75 * central) * rng.uniform(0.6, 1.35), 10.0, 120.0);
  const double roll = rng.uniform();
  Building b;
  if (roll < 0.45) {
    b = makeBox(c, w, d, h);
  } else if (roll < 0.65) {
    b = makeBox(c, w, d, std::max(h, 25.0));
    b.shape = Shape::Tiered;
    b.tiers = rng.integerIfRange(2, 4);
    b.taper = rng.uniform(0.65, 0.85);
  } else if (roll < 0.77) {
    b = makeRound(Shape::Cylinder, c, std::min(w, d), h);
  } else if (roll < 0.92) {
    b = makeBox(c, w, d, h);
    b.shape = Shape::LShape;
    b.cut = {rng.uniform(0.3, 0.6), rng.uniform(0.3, 0.6)};
    b.yaw_deg = 90.0 * rng.integerIfRange(0, 3);
  } else {
    b = makeBox(c, w, d, std::max(h, 30.0));
    addSpire(b, rng.uniform(0.15, 0.25));
  }
  b.windows = rng.pickIfRange({Windows::Grid, Windows::Grid, Windows::Glass, Windows::Glass,
                               Windows::Ribbon, Windows::None});
  paint(b,
        rng.pickIfRange({Color::Grey, Color::Grey, Color::White, Color::Beige, Color::Blue,
                         Color::Black, Color::Brown}),
        rng);
  return b;
}

}  // namespace

void buildDowntown(City& city) {
  const double h = city.half();
  const StreetGrid grid = makeStreetGrid(city, 72, 92, -h, {14, 14, 16, 20});
  placeLandmarks(city, downtownLandmark);
  Rng& rng = city.rng();
  for (const Rect& block : blocksOf(city, grid, -h)) {
    for (const Rect& lot : splitLots(rng, block, 34, 13, city.margin() + 0.2)) {
      if (rng.chance(0.05)) {
        plantTrees(city, lot);
        continue;
      }
      Building b = tower(city, lot);
      // A lot next to a landmark may be cut into: try the tower smaller before giving up.
      for (double scale : {1.0, 0.7, 0.45}) {
        Building s = b;
        s.size = scale * b.size;
        if (s.size.x < 6 || s.size.y < 6) break;
        if (city.place(s)) break;
      }
    }
  }
}

}  // namespace fsd::worlds::gen
