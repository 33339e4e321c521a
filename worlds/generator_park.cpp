// Park: open lawns kept free, paths crossing the park, trees in clumps and alone, and a few
// pavilions, domes and pagodas.
#include <algorithm>
#include <cmath>

#include "worlds/detail/generator_buildings.h"
#include "worlds/detail/generator_landmarks.h"
#include "worlds/detail/generator_styles.h"

namespace fsd::worlds::gen {
namespace {

Building parkLandmark(City& city, Vec2 at, double foot) {
  Building b = genericLandmark(
      city, at, foot,
      {Shape::Pagoda, Shape::Pagoda, Shape::Dome, Shape::Dome, Shape::Tiered, Shape::Cylinder,
       Shape::Box},
      {Color::Red, Color::Orange, Color::Yellow, Color::Purple, Color::Pink, Color::White,
       Color::Blue, Color::Green, Color::Brown, Color::Black, Color::Beige, Color::Grey},
      {Windows::None, Windows::Louvered, Windows::Grid, Windows::Glass}, 18, 75);
  if (b.shape == Shape::Cylinder) b.tags.push_back("tower");
  return b;
}

// Where a straight path through `p` along `dir` enters and leaves the city square.
void pathAcross(City& city, Vec2 p, Vec2 dir, double width) {
  const double lim = city.half();
  double tlo = -1e9, thi = 1e9;
  for (int axis = 0; axis < 2; ++axis) {
    const double o = axis == 0 ? p.x : p.y, d = axis == 0 ? dir.x : dir.y;
    if (std::abs(d) < 1e-9) continue;
    double t0 = (-lim - o) / d, t1 = (lim - o) / d;
    if (t0 > t1) std::swap(t0, t1);
    tlo = std::max(tlo, t0);
    thi = std::min(thi, t1);
  }
  if (thi - tlo < 20) return;
  city.addStreet(p + tlo * dir, p + thi * dir, width);
}

Building tree(City& city, Vec2 at) {
  Rng& rng = city.rng();
  const double d = rng.uniform(4, 9.5);
  Building t = makeRound(Shape::Tree, at, d, d * rng.uniform(1.2, 1.9));
  paint(t,
        rng.chance(0.85)
            ? Color::Green
            : rng.pickIfRange({Color::Yellow, Color::Orange, Color::Red, Color::Brown}),
        rng);
  return t;
}

Building folly(City& city, Vec2 at) {
  Rng& rng = city.rng();
  const double roll = rng.uniform();
  Building b;
  if (roll < 0.45) {
    const double w = rng.uniform(8, 16);
    b = makeBox(at, w, w * rng.uniform(0.6, 1.0), rng.uniform(4, 7), rng.uniform(-90, 90));
    if (rng.chance(0.4)) {
      b.shape = Shape::House;
      b.roof = Roof::Pitched;
      b.roof_height = b.height * rng.uniform(0.3, 0.45);
    }
    b.tags.push_back("pavilion");
    paint(b, rng.pickIfRange({Color::White, Color::Beige, Color::Brown, Color::Green}), rng);
  } else if (roll < 0.7) {
    const double d = rng.uniform(9, 18);
    b = makeRound(Shape::Dome, at, d, d * rng.uniform(0.55, 0.9));
    paint(b, rng.pickIfRange({Color::White, Color::Beige, Color::Green, Color::Grey}), rng);
  } else if (roll < 0.9) {
    const double w = rng.uniform(8, 13);
    b = makeBox(at, w, w, rng.uniform(10, 24), rng.uniform(-45, 45));
    b.shape = Shape::Pagoda;
    b.roof = Roof::Flared;
    b.tiers = rng.integerIfRange(2, 5);
    b.taper = rng.uniform(0.75, 0.9);
    b.windows = rng.chance(0.5) ? Windows::Louvered : Windows::None;
    paint(b, rng.pickIfRange({Color::Red, Color::Brown, Color::Grey, Color::Beige}), rng);
  } else {
    b = makeBox(at, rng.uniform(3, 5), rng.uniform(3, 5), rng.uniform(2.5, 3.5),
                rng.uniform(-90, 90));
    b.tags.push_back("shed");
    paint(b, rng.pickIfRange({Color::Green, Color::Brown, Color::White}), rng);
  }
  return b;
}

}  // namespace

void buildPark(City& city) {
  Rng& rng = city.rng();
  const double h = city.half(), s = 2 * h;
  pathAcross(city, {rng.uniform(-0.2, 0.2) * s, 0}, {0, 1}, 14);
  pathAcross(city, {0, rng.uniform(-0.2, 0.2) * s}, {1, 0}, 14);
  const int diagonals = 1 + static_cast<int>(s / 300);
  for (int i = 0; i < diagonals; ++i) {
    const double a = rng.uniform(0, kPi);
    pathAcross(city, {rng.uniform(-0.35, 0.35) * s, rng.uniform(-0.35, 0.35) * s},
               {std::cos(a), std::sin(a)}, rng.uniform(12, 13));
  }
  placeLandmarks(city, parkLandmark);

  // Lawns: open ground that nothing may take later.
  const int lawns = std::max(2, static_cast<int>(s * s / 70000));
  for (int i = 0, tries = 0; i < lawns && tries < 50 * lawns; ++tries) {
    const Vec2 c{rng.uniform(-0.8, 0.8) * h, rng.uniform(-0.8, 0.8) * h};
    const double r = rng.uniform(0.04, 0.09) * s;
    const Footprint lawn = circleFootprint(c, r);
    if (!city.isFree(lawn)) continue;
    city.keepOpen(lawn);
    ++i;
  }

  const double area = s * s;
  const int clumps = std::max(3, static_cast<int>(area / 22000));
  for (int i = 0; i < clumps; ++i) {
    const Vec2 c{rng.uniform(-h, h), rng.uniform(-h, h)};
    const double spread = rng.uniform(10, 24);
    const int n = rng.integerIfRange(5, 12);
    for (int k = 0; k < n; ++k)
      city.place(tree(city, c + spread * Vec2{rng.normalCosine(), rng.normalCosine()}));
  }
  const int singles = static_cast<int>(area / 9000);
  for (int i = 0; i < singles; ++i)
    city.place(tree(city, {rng.uniform(-h, h), rng.uniform(-h, h)}));
  const int follies = std::max(3, static_cast<int>(area / 25000));
  for (int i = 0; i < follies; ++i) {
    for (int tries = 0; tries < 10; ++tries) {
      if (city.place(folly(city, {rng.uniform(-h, h), rng.uniform(-h, h)}))) break;
    }
  }
}

}  // namespace fsd::worlds::gen
