#include "worlds/world.h"

#include <algorithm>
#include <limits>

#include "worlds/footprint.h"

namespace fsd::worlds {

bool Building::hasTag(const std::string& tag) const {
  return std::find(tags.begin(), tags.end(), tag) != tags.end();
}

const Building* World::find(const std::string& id) const {
  for (const Building& b : buildings) {
    if (b.id == id) return &b;
  }
  return nullptr;
}

Bounds defaultBounds(const std::vector<Building>& buildings) {
  if (buildings.empty()) return {{-100, -100, 0}, {100, 100, 150}};
  const double inf = std::numeric_limits<double>::infinity();
  Vec2 lo{inf, inf}, hi{-inf, -inf};
  double tallest = 0;
  for (const Building& b : buildings) {
    const Extent2 e = extentOf(footprintOf(b));
    lo.x = std::min(lo.x, e.min.x);
    lo.y = std::min(lo.y, e.min.y);
    hi.x = std::max(hi.x, e.max.x);
    hi.y = std::max(hi.y, e.max.y);
    tallest = std::max(tallest, b.height);
  }
  const double m = kMaxWorldCoordinate;
  return {{std::max(-m, lo.x - 100), std::max(-m, lo.y - 100), 0},
          {std::min(m, hi.x + 100), std::min(m, hi.y + 100), std::max(150.0, tallest + 50)}};
}

double defaultRoofHeight(const Building& b) {
  if (b.shape == Shape::House) return 0.35 * b.height;
  if (b.roof == Roof::Spire) return 0.3 * b.height;
  return 0;
}

}  // namespace fsd::worlds
