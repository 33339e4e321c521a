// Harbor, the style held out for unseen-world evaluation: water along the south edge with quays
// (low piers tagged quay) reaching into it and a lighthouse, cranes (boxes tagged crane) and
// container stacks on the apron, a quay road, then warehouses and offices on a street grid.
// Harbor alone uses `fan` windows and the words crane, lighthouse, quay and warehouse.
#include <algorithm>
#include <cmath>

#include "worlds/detail/generator_buildings.h"
#include "worlds/detail/generator_landmarks.h"
#include "worlds/detail/generator_streets.h"
#include "worlds/detail/generator_styles.h"

namespace fsd::worlds::gen {
namespace {

Building harborLandmark(City& city, Vec2 at, double foot) {
  Building b = genericLandmark(
      city, at, foot, {Shape::Box, Shape::Tiered, Shape::Cylinder, Shape::Dome, Shape::LShape},
      {Color::Red, Color::Orange, Color::Yellow, Color::Purple, Color::Pink, Color::White,
       Color::Blue, Color::Green, Color::Brown, Color::Black, Color::Beige, Color::Grey},
      {Windows::Fan, Windows::Fan, Windows::Ribbon, Windows::Glass, Windows::Grid, Windows::None},
      25, 95);
  if (b.shape == Shape::Cylinder) b.tags.push_back("tower");
  return b;
}

Building crane(City& city, Vec2 at, double w, double d) {
  Rng& rng = city.rng();
  Building b = makeBox(at, w, d, rng.uniform(30, 55));
  b.tags.push_back("crane");
  b.name = "crane";
  paint(b,
        rng.pickIfRange(
            {Color::Yellow, Color::Yellow, Color::Red, Color::Orange, Color::Blue, Color::White}),
        rng);
  return b;
}

Building warehouse(City& city, const Rect& lot) {
  Rng& rng = city.rng();
  const double w = lot.width() - rng.uniform(0, 1.5), d = lot.depth() - rng.uniform(0, 1.5);
  const double roll = rng.uniform();
  Building b = makeBox(lot.center(), w, d, rng.uniform(8, 16));
  if (roll < 0.3) {
    b.shape = Shape::House;  // a gabled warehouse
    b.roof = Roof::Pitched;
    b.roof_height = b.height * rng.uniform(0.2, 0.35);
  }
  if (roll < 0.75) {
    b.tags.push_back("warehouse");
    b.windows = rng.pickIfRange({Windows::Louvered, Windows::Fan, Windows::None});
    paint(b,
          rng.pickIfRange(
              {Color::Brown, Color::Red, Color::Grey, Color::Beige, Color::Blue, Color::Green}),
          rng);
  } else {
    // Harbour offices: taller, with the fan-shaped windows no other style has.
    b.height = rng.uniform(12, 32);
    b.windows = rng.pickIfRange({Windows::Fan, Windows::Fan, Windows::Ribbon, Windows::Grid});
    paint(b, rng.pickIfRange({Color::White, Color::Beige, Color::Grey, Color::Blue}), rng);
  }
  return b;
}

// The strip along the water: the lighthouse, piers, then cranes and container stacks.
void waterfront(City& city, double water, double apron) {
  Rng& rng = city.rng();
  const double h = city.half(), m = city.margin();
  const double yWater = -h + water;  // the waterline
  {
    const double side = rng.chance(0.5) ? 1 : -1;
    const Vec2 at{side * (h - std::min(30.0, 0.2 * h)), -h + water * 0.45};
    Building b = makeRound(Shape::Cylinder, at, std::min(8.0, 0.5 * water), rng.uniform(28, 42));
    addSpire(b, rng.uniform(0.12, 0.2));
    b.tags = {"landmark", "lighthouse"};
    b.name = "lighthouse";
    paint(b, rng.pickIfRange({Color::White, Color::Red}), rng);
    city.placeLandmark(b);
  }
  const double pierLen = water - 3;
  for (double x = -h + rng.uniform(15, 35); x < h - 15; x += rng.uniform(50, 80)) {
    const double pw = rng.uniform(10, 16);
    Building b = makeBox({x, -h + 1.5 + pierLen / 2}, pw, pierLen, rng.uniform(2, 3));
    b.tags.push_back("quay");
    b.name = "quay";
    paint(b, rng.pickIfRange({Color::Grey, Color::Brown, Color::Beige}), rng);
    city.place(b);
  }
  const double cy = yWater + m + apron / 2;
  for (double x = -h + rng.uniform(6, 16); x < h - 8;) {
    if (rng.chance(0.55)) {
      const double w = std::min(10.0, apron * 0.5), d = apron - 2;
      Building b = crane(city, {x + w / 2, cy}, w, d);
      if (rng.chance(0.25) && city.isLandmarkPhraseFree(b)) {
        b.tags.insert(b.tags.begin(), kLandmarkTag);
        if (!city.placeLandmark(b)) city.place(b);
      } else {
        city.place(b);
      }
      x += w + m + rng.uniform(4, 14);
    } else {
      const double w = rng.uniform(10, 14), d = std::min(apron - 2, rng.uniform(5, 12));
      Building b = makeBox({x + w / 2, cy + rng.uniform(-1, 1)}, w, d, rng.uniform(2.6, 8));
      b.tags.push_back("container");
      paint(b, rng.pickIfRange({Color::Red, Color::Blue, Color::Green, Color::Orange, Color::Grey}),
            rng);
      city.place(b);
      x += w + m + rng.uniform(1, 5);
    }
  }
  // Open water: nothing else goes south of the waterline.
  city.keepOpen(rectFootprint({-h - 10, -h - 10, h + 10, yWater}));
}

}  // namespace

void buildHarbor(City& city) {
  Rng& rng = city.rng();
  const double h = city.half(), s = 2 * h;
  const double water = std::clamp(0.1 * s, 14.0, 70.0);
  const double apron = std::clamp(0.05 * s, 12.0, 24.0);
  const double roadW = std::max(city.streetMin(), s < 300 ? 14.0 : 20.0);
  const double roadY = -h + water + city.margin() + apron + city.margin() + roadW / 2;
  city.addStreet({-h, roadY}, {h, roadY}, roadW);
  waterfront(city, water, apron);
  const double yLo = roadY + roadW / 2;
  const StreetGrid grid = makeStreetGrid(city, 85, 115, yLo, {14, 16, 18});
  placeLandmarks(city, harborLandmark);
  const double gap = city.margin() + 0.2;
  for (const Rect& block : blocksOf(city, grid, yLo)) {
    for (const Rect& lot : splitLots(rng, block, 48, 14, gap)) {
      Building b = warehouse(city, lot);
      if (!city.place(b)) {
        b.size = 0.6 * b.size;
        city.place(b);
      }
    }
  }
}

}  // namespace fsd::worlds::gen
