// Industrial: large low halls (boxes and L-shapes) on big blocks, rows of storage tanks
// (cylinders tagged tank) and thin chimneys (cylinders tagged and named chimney) beside them.
#include <algorithm>
#include <cmath>

#include "worlds/detail/generator_buildings.h"
#include "worlds/detail/generator_landmarks.h"
#include "worlds/detail/generator_streets.h"
#include "worlds/detail/generator_styles.h"

namespace fsd::worlds::gen {
namespace {

Building chimney(City& city, Vec2 at, double hLo, double hHi) {
  Rng& rng = city.rng();
  Building b = makeRound(Shape::Cylinder, at, rng.uniform(2.5, 5), rng.uniform(hLo, hHi));
  b.tags.push_back("chimney");
  b.name = "chimney";
  paint(b, rng.pickIfRange({Color::Red, Color::Brown, Color::Grey, Color::White, Color::Black}),
        rng);
  return b;
}

Building tank(City& city, Vec2 at, double diameter) {
  Rng& rng = city.rng();
  Building b = makeRound(Shape::Cylinder, at, diameter, rng.uniform(0.5, 1.1) * diameter + 3);
  b.tags.push_back("tank");
  paint(b, rng.pickIfRange({Color::White, Color::White, Color::Grey, Color::Beige, Color::Green}),
        rng);
  return b;
}

Building industrialLandmark(City& city, Vec2 at, double foot) {
  Rng& rng = city.rng();
  const double roll = rng.uniform();
  if (roll < 0.35) {
    Building b = chimney(city, at, 45, 110);
    b.size = {rng.uniform(4, 7), 0};
    b.size.y = b.size.x;
    paint(b,
          rng.pickIfRange({Color::Red, Color::White, Color::Orange, Color::Black, Color::Brown,
                           Color::Yellow, Color::Blue, Color::Grey}),
          rng);
    return b;
  }
  if (roll < 0.6) {
    Building b = tank(city, at, std::max(10.0, foot * rng.uniform(0.7, 1.0)));
    b.height = rng.uniform(16, 45);
    paint(b,
          rng.pickIfRange({Color::Red, Color::Orange, Color::Yellow, Color::Blue, Color::Green,
                           Color::Purple, Color::Pink, Color::White}),
          rng);
    return b;
  }
  return genericLandmark(
      city, at, foot, {Shape::Tiered, Shape::Box, Shape::LShape, Shape::Cylinder},
      {Color::Red, Color::Orange, Color::Yellow, Color::Blue, Color::Green, Color::Purple,
       Color::Pink, Color::White, Color::Black},
      {Windows::Ribbon, Windows::Grid, Windows::Louvered, Windows::None}, 30, 90);
}

Building hall(City& city, const Rect& r) {
  Rng& rng = city.rng();
  Building b = makeBox(r.center(), r.width(), r.depth(), rng.uniform(8, 17));
  if (rng.chance(0.25)) {
    b.shape = Shape::LShape;
    b.cut = {rng.uniform(0.3, 0.55), rng.uniform(0.3, 0.55)};
    b.yaw_deg = 90.0 * rng.integerIfRange(0, 3);
    if (b.yaw_deg == 90 || b.yaw_deg == 270) std::swap(b.size.x, b.size.y);
  }
  b.tags.push_back("hall");
  b.windows = rng.pickIfRange({Windows::Ribbon, Windows::Ribbon, Windows::None, Windows::Louvered});
  paint(b,
        rng.pickIfRange({Color::Grey, Color::Grey, Color::Beige, Color::Blue, Color::White,
                         Color::Brown, Color::Green}),
        rng);
  return b;
}

// The strip left beside a hall: a row of tanks, a chimney or two, or a small office.
void fillYard(City& city, const Rect& yard) {
  Rng& rng = city.rng();
  const double w = yard.width(), d = yard.depth();
  if (std::min(w, d) < 5) return;
  const double roll = rng.uniform();
  if (roll < 0.45 && std::min(w, d) >= 8) {
    const double dia = std::min(std::min(w, d), rng.uniform(9, 18));
    const bool alongX = w >= d;
    const double len = alongX ? w : d;
    const int n =
        std::max(1, static_cast<int>((len + city.margin()) / (dia + city.margin() + 0.5)));
    for (int i = 0; i < n; ++i) {
      const double t = (i + 0.5) / n;
      const Vec2 at =
          alongX ? Vec2{yard.x0 + t * w, yard.center().y} : Vec2{yard.center().x, yard.y0 + t * d};
      city.place(tank(city, at, dia));
    }
  } else if (roll < 0.8) {
    const int n = rng.integerIfRange(1, 2);
    for (int i = 0; i < n; ++i) {
      const Vec2 at{rng.uniform(yard.x0 + 3, std::max(yard.x0 + 3, yard.x1 - 3)),
                    rng.uniform(yard.y0 + 3, std::max(yard.y0 + 3, yard.y1 - 3))};
      city.place(chimney(city, at, 25, 55));
    }
  } else {
    Building b = makeBox(yard.center(), w * rng.uniform(0.6, 1.0), d * rng.uniform(0.6, 1.0),
                         rng.uniform(6, 22));
    b.windows = rng.pickIfRange({Windows::Grid, Windows::Ribbon});
    paint(b, rng.pickIfRange({Color::White, Color::Grey, Color::Beige}), rng);
    city.place(b);
  }
}

}  // namespace

void buildIndustrial(City& city) {
  const double h = city.half();
  const StreetGrid grid = makeStreetGrid(city, 105, 145, -h, {16, 18, 20});
  placeLandmarks(city, industrialLandmark);
  Rng& rng = city.rng();
  const double gap = city.margin() + 0.2;
  for (const Rect& block : blocksOf(city, grid, -h)) {
    for (const Rect& lot : splitLots(rng, block, 62, 18, gap)) {
      // The hall takes most of the lot along its long side; the rest is yard.
      const bool alongX = lot.width() >= lot.depth();
      const double len = alongX ? lot.width() : lot.depth();
      const double hallLen = len * rng.uniform(0.6, 0.85);
      Rect hallRect = lot, yard = lot;
      const bool yardFirst = rng.chance(0.5);
      if (alongX) {
        if (yardFirst) {
          hallRect.x0 = lot.x1 - hallLen;
          yard.x1 = hallRect.x0 - gap;
        } else {
          hallRect.x1 = lot.x0 + hallLen;
          yard.x0 = hallRect.x1 + gap;
        }
      } else {
        if (yardFirst) {
          hallRect.y0 = lot.y1 - hallLen;
          yard.y1 = hallRect.y0 - gap;
        } else {
          hallRect.y1 = lot.y0 + hallLen;
          yard.y0 = hallRect.y1 + gap;
        }
      }
      if (!city.place(hall(city, hallRect))) {
        Building small = hall(city, hallRect);
        small.size = 0.6 * small.size;
        city.place(small);
      }
      fillYard(city, yard);
    }
  }
}

}  // namespace fsd::worlds::gen
