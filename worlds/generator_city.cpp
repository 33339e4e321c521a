#include "worlds/detail/generator_city.h"

#include <algorithm>
#include <cmath>

#include "worlds/describe.h"

namespace fsd::worlds::gen {

namespace {

double round1(double v) {
  return std::round(v * 10) / 10;
}
double round2(double v) {
  return std::round(v * 100) / 100;
}

Vec2 unit(Vec2 v) {
  const double n = norm(v);
  return n > 0 ? (1.0 / n) * v : v;
}

// Files hold 0.1 m and 0.01 fractions; rounding before the checks makes what is checked what is
// written.
void normalise(Building& b) {
  b.center = {round1(b.center.x), round1(b.center.y)};
  b.size = {std::max(0.5, round1(b.size.x)), std::max(0.5, round1(b.size.y))};
  const bool round = b.shape == Shape::Cylinder || b.shape == Shape::Dome || b.shape == Shape::Tree;
  if (round) b.size.y = b.size.x;
  b.height = std::max(1.0, round1(b.height));
  if (b.shape == Shape::Dome) b.height = std::max(b.height, round1(b.size.x / 2 + 0.1));
  if (b.shape == Shape::Tree) b.height = std::max(b.height, b.size.x);
  b.yaw_deg = round1(wrapDeg(b.yaw_deg));
  if (b.yaw_deg == 0) b.yaw_deg = 0;  // no negative zero in files
  b.taper = std::clamp(round2(b.taper), 0.3, 1.0);
  b.cut = {std::clamp(round2(b.cut.x), 0.1, 0.9), std::clamp(round2(b.cut.y), 0.1, 0.9)};
  if (b.shape == Shape::House || b.roof == Roof::Spire) {
    b.roof_height = std::clamp(round1(b.roof_height), 0.5, b.height - 0.5);
  } else {
    b.roof_height = 0;
  }
}

}  // namespace

Footprint inflate(const Footprint& f, double m) {
  Footprint out;
  for (const FootprintPart& p : f.parts) {
    FootprintPart q = p;
    if (p.circle) {
      q.radius += m;
    } else {
      const std::size_t n = p.polygon.size();
      for (std::size_t i = 0; i < n; ++i) {
        const Vec2 prev = p.polygon[(i + n - 1) % n], cur = p.polygon[i],
                   next = p.polygon[(i + 1) % n];
        const Vec2 e1 = unit(cur - prev), e2 = unit(next - cur);
        const Vec2 n1{e1.y, -e1.x}, n2{e2.y, -e2.x};  // outward for counter-clockwise polygons
        // The corner where both edges, moved out by m, meet.
        const double k = 1 + dot(n1, n2);
        q.polygon[i] = cur + (k > 1e-9 ? m / k : m) * (n1 + n2);
      }
    }
    out.parts.push_back(q);
  }
  return out;
}

Footprint rectFootprint(const Rect& r) {
  FootprintPart p;
  p.polygon = {{r.x0, r.y0}, {r.x1, r.y0}, {r.x1, r.y1}, {r.x0, r.y1}};
  Footprint f;
  f.parts.push_back(p);
  return f;
}

Footprint circleFootprint(Vec2 c, double radius) {
  FootprintPart p;
  p.circle = true;
  p.center = c;
  p.radius = radius;
  Footprint f;
  f.parts.push_back(p);
  return f;
}

City::City(const GeneratorConfig& config)
    : config_(config),
      half_(config.size_m / 2),
      // Mixing the style into the seed keeps seed 7 of two styles from sharing their draws.
      rng_(config.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(config.style) + 1),
      open_(-half_ - 20, half_ + 20, 24),
      taken_(-half_ - 20, half_ + 20, 16) {}

void City::addStreet(Vec2 from, Vec2 to, double width) {
  Street s;
  s.from = {round1(from.x), round1(from.y)};
  s.to = {round1(to.x), round1(to.y)};
  s.width = std::max(streetMin(), round1(width));
  if (norm(s.to - s.from) < 1) return;
  streets_.push_back(s);
  // Long streets go into the grid in pieces so that each piece covers only the cells it crosses.
  const double len = norm(s.to - s.from);
  const int pieces = std::max(1, static_cast<int>(std::ceil(len / 40)));
  for (int k = 0; k < pieces; ++k) {
    Street piece = s;
    piece.from = s.from + (static_cast<double>(k) / pieces) * (s.to - s.from);
    piece.to = s.from + (static_cast<double>(k + 1) / pieces) * (s.to - s.from);
    open_.add(streetFootprint(piece));
  }
}

void City::keepOpen(const Footprint& f) {
  open_.add(f);
}

bool City::fits(const Building& b) const {
  const Footprint f = footprintOf(b);
  const Extent2 e = extentOf(f);
  const double lim = half_ - 1;
  if (e.min.x < -lim || e.min.y < -lim || e.max.x > lim || e.max.y > lim) return false;
  const Footprint grown = inflate(f, margin());
  return !open_.overlapsAny(grown) && !taken_.overlapsAny(grown);
}

bool City::place(Building b) {
  normalise(b);
  if (!fits(b)) return false;
  taken_.add(footprintOf(b));
  buildings_.push_back(std::move(b));
  return true;
}

bool City::isLandmarkPhraseFree(const Building& b) const {
  return landmarkPhrases_.count(describe(b)) == 0;
}

bool City::placeLandmark(Building b) {
  if (!b.isLandmark()) b.tags.insert(b.tags.begin(), kLandmarkTag);
  normalise(b);
  const std::string phrase = describe(b);
  if (landmarkPhrases_.count(phrase)) return false;
  if (!place(b)) return false;
  landmarkPhrases_.insert(phrase);
  return true;
}

}  // namespace fsd::worlds::gen
