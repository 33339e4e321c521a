#include "worlds/detail/generator_landmarks.h"

#include <algorithm>
#include <cmath>

#include "worlds/detail/generator_buildings.h"

namespace fsd::worlds::gen {

Building genericLandmark(City& city, Vec2 at, double foot, std::initializer_list<Shape> shapes,
                         std::initializer_list<Color> colors,
                         std::initializer_list<Windows> windows, double hLo, double hHi) {
  Rng& rng = city.rng();
  const Shape shape = rng.pickIfRange(shapes);
  const double w = foot * rng.uniform(0.65, 1.0);
  const double d = foot * rng.uniform(0.65, 1.0);
  const double h = rng.uniform(hLo, hHi);
  Building b;
  switch (shape) {
    case Shape::Cylinder: b = makeRound(Shape::Cylinder, at, 0.75 * std::min(w, d), h); break;
    case Shape::Dome:
      b = makeRound(Shape::Dome, at, std::min(w, d), std::max(h * 0.7, 0.6 * w));
      break;
    default:
      b = makeBox(at, w, d, h, 0);
      b.shape = shape;
      b.roof = defaultRoof(shape);
      break;
  }
  if (shape == Shape::Tiered) {
    b.tiers = rng.integerIfRange(2, 5);
    b.taper = rng.uniform(0.6, 0.85);
  } else if (shape == Shape::Pagoda) {
    b.tiers = rng.integerIfRange(3, 7);
    b.taper = rng.uniform(0.72, 0.9);
    b.height = std::min(b.height, 12.0 * b.tiers);
  } else if (shape == Shape::LShape) {
    b.cut = {rng.uniform(0.35, 0.6), rng.uniform(0.35, 0.6)};
  }
  if (roofAllowed(shape, Roof::Spire) && rng.chance(0.3)) addSpire(b, rng.uniform(0.15, 0.3));
  b.windows = rng.pickIfRange(windows);
  paint(b, rng.pickIfRange(colors), rng);
  return b;
}

void placeLandmarks(City& city, LandmarkMaker make) {
  const double size = city.config().size_m, h = city.half();
  const double inset = std::min(50.0, 0.1 * size);
  const double inner = size - 2 * inset;
  const int k = std::max(3, static_cast<int>(std::ceil(inner / 110)));
  const double cell = inner / k;
  const double foot = std::min(30.0, 0.3 * cell);
  Rng& rng = city.rng();
  for (int j = 0; j < k; ++j) {
    for (int i = 0; i < k; ++i) {
      const Vec2 centre{-h + inset + (i + 0.5) * cell, -h + inset + (j + 0.5) * cell};
      // Near the cell's centre first, then further out: a landmark near every centre keeps
      // every inner point within about 100 m of one.
      for (int attempt = 0; attempt < 120; ++attempt) {
        const double reach = attempt < 60 ? 0.3 * cell * attempt / 60.0
                                          : 0.3 * cell + 0.2 * cell * (attempt - 60) / 60.0;
        const double a = rng.uniform(0, 2 * kPi);
        const Vec2 at = centre + reach * Vec2{std::cos(a), std::sin(a)};
        const double f = attempt < 60 ? foot : foot * 0.7;
        if (city.placeLandmark(make(city, at, f))) break;
      }
    }
  }
  for (int attempt = 0; city.landmarkCount() < 8 && attempt < 4000; ++attempt) {
    const Vec2 at{rng.uniform(-h, h), rng.uniform(-h, h)};
    // Small footprints last: a crowded small city still finds room for its eighth landmark.
    const double f = std::max(8.0, foot * 0.6) * (1.0 - 0.4 * attempt / 4000.0);
    if (attempt < 3000) {
      city.placeLandmark(make(city, at, f));
    } else {
      // A slim tower fits where nothing else does.
      Building b = makeRound(Shape::Cylinder, at, 5, rng.uniform(25, 70));
      b.tags.push_back("tower");
      paint(b, kAllColors[static_cast<std::size_t>(rng.integerIfRange(0, 11))], rng);
      city.placeLandmark(b);
    }
  }
}

}  // namespace fsd::worlds::gen
