#include "worlds/generator_common.h"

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

FootprintGrid::FootprintGrid(double lo, double hi, double cell)
    : lo_(lo), cell_(cell), n_(std::max(1, static_cast<int>(std::ceil((hi - lo) / cell)))) {
  cells_.resize(static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_));
}

void FootprintGrid::cellRange(const Extent2& e, int& i0, int& i1, int& j0, int& j1) const {
  auto idx = [&](double v) {
    return std::clamp(static_cast<int>(std::floor((v - lo_) / cell_)), 0, n_ - 1);
  };
  i0 = idx(e.min.x);
  i1 = idx(e.max.x);
  j0 = idx(e.min.y);
  j1 = idx(e.max.y);
}

void FootprintGrid::add(const Footprint& f) {
  const int id = static_cast<int>(prints_.size());
  prints_.push_back(f);
  stamp_.push_back(0);
  int i0, i1, j0, j1;
  cellRange(extentOf(f), i0, i1, j0, j1);
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) cells_[static_cast<std::size_t>(j * n_ + i)].push_back(id);
  }
}

bool FootprintGrid::overlapsAny(const Footprint& f) const {
  ++tick_;
  int i0, i1, j0, j1;
  cellRange(extentOf(f), i0, i1, j0, j1);
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      for (int id : cells_[static_cast<std::size_t>(j * n_ + i)]) {
        if (stamp_[static_cast<std::size_t>(id)] == tick_) continue;
        stamp_[static_cast<std::size_t>(id)] = tick_;
        if (footprintsOverlap(f, prints_[static_cast<std::size_t>(id)])) return true;
      }
    }
  }
  return false;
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

StreetGrid makeStreetGrid(City& city, double gapLo, double gapHi, double yLo,
                          std::initializer_list<double> widths) {
  StreetGrid g;
  const double h = city.half();
  auto lines = [&](double lo, std::vector<double>& at, std::vector<double>& w) {
    const double span = h - lo;
    // Small cities still get a street or two: the gaps shrink with the city.
    const double scale = std::max(35.0 / gapLo, std::min(1.0, span / (2.2 * gapHi)));
    double x = lo + city.rng().uniform(0.45, 0.7) * gapLo * scale;
    while (x < h - 0.45 * gapLo * scale) {
      at.push_back(x);
      w.push_back(std::max(city.streetMin(), city.rng().pickIfRange(widths)));
      x += city.rng().uniform(gapLo, gapHi) * scale;
    }
  };
  lines(-h, g.xs, g.xw);
  lines(yLo, g.ys, g.yw);
  for (std::size_t i = 0; i < g.xs.size(); ++i)
    city.addStreet({g.xs[i], yLo}, {g.xs[i], h}, g.xw[i]);
  for (std::size_t i = 0; i < g.ys.size(); ++i)
    city.addStreet({-h, g.ys[i]}, {h, g.ys[i]}, g.yw[i]);
  // Widths as written (rounded), so that the blocks keep clear of the streets actually stored.
  std::size_t k = city.streets().size() - g.xs.size() - g.ys.size();
  for (double& w : g.xw) w = city.streets()[k++].width;
  for (double& w : g.yw) w = city.streets()[k++].width;
  return g;
}

std::vector<Rect> blocksOf(const City& city, const StreetGrid& g, double yLo) {
  const double h = city.half(), m = city.margin() + 0.2;
  auto bands = [&](double lo, const std::vector<double>& at, const std::vector<double>& w) {
    std::vector<std::pair<double, double>> out;
    double start = lo + 1 + m;
    for (std::size_t i = 0; i < at.size(); ++i) {
      out.push_back({start, at[i] - w[i] / 2 - m});
      start = at[i] + w[i] / 2 + m;
    }
    out.push_back({start, h - 1 - m});
    return out;
  };
  std::vector<Rect> blocks;
  for (const auto& [y0, y1] : bands(yLo, g.ys, g.yw)) {
    for (const auto& [x0, x1] : bands(-h, g.xs, g.xw)) {
      if (x1 - x0 > 4 && y1 - y0 > 4) blocks.push_back({x0, y0, x1, y1});
    }
  }
  return blocks;
}

std::vector<Rect> splitLots(Rng& rng, const Rect& r, double maxSide, double minSide, double gap) {
  const bool alongX = r.width() >= r.depth();
  const double len = alongX ? r.width() : r.depth();
  if (len <= maxSide || len - gap < 2 * minSide) return {r};
  double a = (len - gap) * rng.uniform(0.35, 0.65);
  a = std::clamp(a, minSide, len - gap - minSide);
  Rect lo = r, hi = r;
  if (alongX) {
    lo.x1 = r.x0 + a;
    hi.x0 = lo.x1 + gap;
  } else {
    lo.y1 = r.y0 + a;
    hi.y0 = lo.y1 + gap;
  }
  std::vector<Rect> out = splitLots(rng, lo, maxSide, minSide, gap);
  const std::vector<Rect> more = splitLots(rng, hi, maxSide, minSide, gap);
  out.insert(out.end(), more.begin(), more.end());
  return out;
}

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
