#include "worlds/detail/generator_streets.h"

#include <algorithm>

namespace fsd::worlds::gen {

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

}  // namespace fsd::worlds::gen
