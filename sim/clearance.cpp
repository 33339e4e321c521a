#include "sim/clearance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "core/minimize.h"

namespace fsd::sim {

using worlds::Vec3;

namespace detail {

PrimitiveGrid::PrimitiveGrid(const std::vector<worlds::Primitive>& primitives, double cell_m,
                             double pad_m)
    : cell_(cell_m) {
  if (primitives.empty()) return;
  const worlds::Aabb all = worlds::boundsOf(primitives);
  x0_ = all.min.x - pad_m;
  y0_ = all.min.y - pad_m;
  nx_ = std::max(1, static_cast<int>(std::ceil((all.max.x + pad_m - x0_) / cell_)));
  ny_ = std::max(1, static_cast<int>(std::ceil((all.max.y + pad_m - y0_) / cell_)));
  cells_.assign(static_cast<std::size_t>(nx_) * ny_, {});
  for (std::size_t i = 0; i < primitives.size(); ++i) {
    const worlds::Aabb b = worlds::boundsOf(primitives[i]);
    const int ix0 = cellX(b.min.x - pad_m), ix1 = cellX(b.max.x + pad_m);
    const int iy0 = cellY(b.min.y - pad_m), iy1 = cellY(b.max.y + pad_m);
    for (int iy = iy0; iy <= iy1; ++iy) {
      for (int ix = ix0; ix <= ix1; ++ix) {
        cells_[static_cast<std::size_t>(iy) * nx_ + ix].push_back(static_cast<int>(i));
      }
    }
  }
}

int PrimitiveGrid::cellX(double x) const {
  return std::clamp(static_cast<int>(std::floor((x - x0_) / cell_)), 0, nx_ - 1);
}
int PrimitiveGrid::cellY(double y) const {
  return std::clamp(static_cast<int>(std::floor((y - y0_) / cell_)), 0, ny_ - 1);
}

const std::vector<int>& PrimitiveGrid::at(double x, double y) const {
  if (nx_ == 0) return none_;
  const double fx = (x - x0_) / cell_, fy = (y - y0_) / cell_;
  if (!(fx >= 0 && fy >= 0 && fx < nx_ && fy < ny_)) return none_;
  return cells_[static_cast<std::size_t>(fy) * nx_ + static_cast<std::size_t>(fx)];
}

double PrimitiveGrid::distanceToCell(double x, double y, int ix, int iy) const {
  const double cx0 = x0_ + ix * cell_, cy0 = y0_ + iy * cell_;
  const double dx = std::max({cx0 - x, 0.0, x - (cx0 + cell_)});
  const double dy = std::max({cy0 - y, 0.0, y - (cy0 + cell_)});
  return std::hypot(dx, dy);
}

}  // namespace detail

ClearanceIndex::ClearanceIndex(std::vector<worlds::Primitive> primitives, Config config)
    : primitives_(std::move(primitives)), grid_(primitives_, config.cell_m) {}

double ClearanceIndex::clearance(Vec3 p) const {
  return nearest(p, nullptr);
}

double ClearanceIndex::nearest(Vec3 p, int* primitive) const {
  double best = std::numeric_limits<double>::infinity();
  int best_i = -1;
  if (!grid_.empty()) {
    const int cx = grid_.cellX(p.x), cy = grid_.cellY(p.y);
    const int max_ring = std::max({cx, cy, grid_.nx() - 1 - cx, grid_.ny() - 1 - cy});
    // Rings of cells around the point's cell, nearest first; a primitive is never nearer than
    // its cell, so the search stops once a whole ring lies beyond the best distance found.
    for (int r = 0; r <= max_ring; ++r) {
      double ring_min = std::numeric_limits<double>::infinity();
      for (int iy = cy - r; iy <= cy + r; ++iy) {
        if (iy < 0 || iy >= grid_.ny()) continue;
        const bool edge_row = iy == cy - r || iy == cy + r;
        for (int ix = cx - r; ix <= cx + r; ix += edge_row ? 1 : 2 * r) {
          if (ix >= 0 && ix < grid_.nx()) {
            const double dc = grid_.distanceToCell(p.x, p.y, ix, iy);
            ring_min = std::min(ring_min, dc);
            if (dc < best) {
              for (int i : grid_.cell(ix, iy)) {
                const double d = worlds::distance(primitives_[static_cast<std::size_t>(i)], p);
                if (d < best) best = d, best_i = i;
              }
            }
          }
          if (r == 0) break;
        }
      }
      if (ring_min >= best) break;
    }
  }
  if (primitive) *primitive = best_i;
  return best;
}

namespace {
// The smallest distance from a box to another, 0 when they overlap.
double aabbGap(const worlds::Aabb& u, const worlds::Aabb& v) {
  const double dx = std::max({u.min.x - v.max.x, v.min.x - u.max.x, 0.0});
  const double dy = std::max({u.min.y - v.max.y, v.min.y - u.max.y, 0.0});
  const double dz = std::max({u.min.z - v.max.z, v.min.z - u.max.z, 0.0});
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}
}  // namespace

double ClearanceIndex::segmentClearance(Vec3 a, Vec3 b, double reach, Vec3* at, int* primitive,
                                        double growth) const {
  double best = std::numeric_limits<double>::infinity();
  int best_i = -1;
  Vec3 best_at = a;
  if (!grid_.empty() && reach > 0) {
    const worlds::Aabb seg{{std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)},
                           {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}};
    const bool bounded = std::isfinite(reach);
    const double pad = bounded ? reach + std::max(0.0, growth) : 0;
    // Unbounded reach: every primitive (the cells would be the whole grid anyway).
    std::vector<int> candidates;
    if (bounded) {
      const int ix0 = grid_.cellX(seg.min.x - pad), ix1 = grid_.cellX(seg.max.x + pad);
      const int iy0 = grid_.cellY(seg.min.y - pad), iy1 = grid_.cellY(seg.max.y + pad);
      for (int iy = iy0; iy <= iy1; ++iy)
        for (int ix = ix0; ix <= ix1; ++ix)
          for (int i : grid_.cell(ix, iy)) candidates.push_back(i);
      std::sort(candidates.begin(), candidates.end());
      candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    } else {
      candidates.resize(primitives_.size());
      for (std::size_t i = 0; i < candidates.size(); ++i) candidates[i] = static_cast<int>(i);
    }
    const Vec3 d = b - a;
    const double length = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    constexpr double kTolerance = 1e-4;  // metres along the segment: the distance is 1-Lipschitz
    for (int i : candidates) {
      const worlds::Primitive& prim = primitives_[static_cast<std::size_t>(i)];
      const double gap = aabbGap(worlds::boundsOf(prim), seg);
      if (gap - growth >= std::min(best, reach)) continue;
      auto f = [&](double t) { return worlds::distance(prim, a + d * t) - growth * t; };
      double lo = 0, hi = 1, t = 0, ft = f(0);
      if (length > kTolerance) {
        std::tie(t, ft) = goldenSectionMin(f, lo, hi, length, kTolerance);
        // The ends themselves, which the bracket only approaches.
        if (const double f0 = f(0); f0 <= ft) t = 0, ft = f0;
        if (const double fe = f(1); fe < ft) t = 1, ft = fe;
      }
      if (ft < best) best = ft, best_i = i, best_at = a + d * t;
    }
  }
  if (best >= reach) best_i = -1;
  if (at) *at = best_at;
  if (primitive) *primitive = best_i;
  return best;
}

}  // namespace fsd::sim
