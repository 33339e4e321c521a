// The occupancy map's ray walk: a 3D-DDA over the coarse cells that leaps across empty space, a
// voxel-by-voxel 3D-DDA (asking the tree about each voxel) only in the octants holding occupied
// voxels, and each voxel hit refined with the exact primitives near it; and the depth image cast
// through the camera.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>

#include "sim/detail/occupancy_impl.h"

namespace fsd::sim {

using detail::kRefineWindowVoxels;
using worlds::Vec3;

namespace {
// Rays leap over the empty box around a cell this far from any occupied one (nearer, a leap
// costs more than the plain cell-by-cell steps it saves).
constexpr int kLeap = 3;
// OctoMap's key of the voxel [0, res) on each axis.
constexpr long kKeyOffset = 32768;

long floorDiv(long a, long b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}
}  // namespace

// The first surface in [t_a, t_b]: a voxel-by-voxel walk (a 3D-DDA in doubles, by voxel index)
// that asks the tree about each voxel, and refines the first occupied one with the exact
// primitives near it; or a negative number when there is none. Each voxel is visited once: a
// voxel the surface only passes near is stepped out of by its index, never by a nudge along the
// ray (OctoMap's float castRay, restarted a little past such a voxel, could land back in it when
// the ray ran nearly parallel to its face, and then answered with that face).
double OccupancyMap::Impl::castSegment(Ray& q, double t_a, double t_b, std::size_t cell) const {
  const double t_from = std::max(t_a, q.t_skip);
  const double t_end = std::min(t_b, q.limit);
  if (!(t_end > t_from)) return -1;
  long v[3];
  int step[3];
  double t_next[3];
  // Where the ray leaves voxel v along axis k, computed from v alone so that the same voxel
  // always gives the same bits (t_skip is compared with it).
  auto exitAlong = [&](int k) {
    if (step[k] == 0) return std::numeric_limits<double>::infinity();
    return ((static_cast<double>(v[k]) + (step[k] > 0 ? 1 : 0)) * res - q.o[k]) * q.inv[k];
  };
  for (int k = 0; k < 3; ++k) {
    v[k] = static_cast<long>(std::floor((q.o[k] + t_from * q.r[k]) / res));
    step[k] = q.r[k] > 0 ? 1 : (q.r[k] < 0 ? -1 : 0);
  }
  for (int k = 0; k < 3; ++k) t_next[k] = exitAlong(k);
  auto nextAxis = [&] {
    return t_next[0] < t_next[1] ? (t_next[0] < t_next[2] ? 0 : 2)
                                 : (t_next[1] < t_next[2] ? 1 : 2);
  };
  // Rounding may put the start in a voxel the ray has already left (the one ending at t_skip):
  // step on to the voxel it is in just after t_from.
  for (int axis = nextAxis(); t_next[axis] <= t_from; axis = nextAxis()) {
    v[axis] += step[axis];
    t_next[axis] = exitAlong(axis);
  }
  // A voxel the refinement passed over leaves the exact result of its cell's primitives here.
  std::size_t cached_cell = std::numeric_limits<std::size_t>::max();
  double cached_best = 0;
  double t_in = t_from;
  for (;;) {
    bool in_tree = true;
    octomap::OcTreeKey key;
    for (int k = 0; k < 3; ++k) {
      const long kk = v[k] + kKeyOffset;
      in_tree = in_tree && kk >= 0 && kk < 2 * kKeyOffset;
      key[k] = static_cast<octomap::key_type>(kk);
    }
    const octomap::OcTreeNode* node = in_tree ? tree.search(key) : nullptr;
    const int axis = nextAxis();
    if (node && tree.isNodeOccupied(node)) {
      if (t_in >= q.limit) return -1;
      if (!q.refine) return t_in;
      // The exact surface lies in or just behind this voxel: ask the primitives near it.
      int vc[3];
      bool inside = true;
      for (int a = 0; a < 3; ++a) {
        vc[a] = static_cast<int>(floorDiv(v[a], detail::kCoarse)) - c0[a];
        inside = inside && vc[a] >= 0 && vc[a] < n[a];
      }
      const std::size_t hit_cell = inside ? index(vc) : cell;
      if (hit_cell != cached_cell) {
        double best = std::numeric_limits<double>::infinity();
        for (std::uint32_t k = first[hit_cell]; k < first[hit_cell + 1]; ++k) {
          const auto t =
              worlds::intersectRay(primitives[owners[k]], q.origin, q.ray, std::min(best, q.limit));
          if (t && *t < best) best = *t;
        }
        cached_cell = hit_cell;
        cached_best = best;
      }
      const double window = t_in + kRefineWindowVoxels * res * std::sqrt(3.0) / q.rn;
      if (cached_best <= window) return std::min(cached_best, q.limit);
      // Only a voxel the surface passes near was crossed, not the surface: go on past it (the
      // next segment may start inside this voxel: not again).
      q.t_skip = t_next[axis];
    }
    if (t_next[axis] >= t_end) return -1;
    t_in = t_next[axis];
    v[axis] += step[axis];
    t_next[axis] = exitAlong(axis);
  }
}

// The octants of coarse cell `idx` that the ray crosses in [t_a, t_b], in order; OctoMap is
// asked only in those holding occupied voxels.
double OccupancyMap::Impl::castCell(Ray& q, double t_a, double t_b, std::size_t idx,
                                    const int cell[3]) const {
  const std::uint8_t mask = octants[idx];
  double cuts[5];
  int nc = 0;
  cuts[nc++] = t_a;
  double mid[3];
  for (int k = 0; k < 3; ++k) {
    mid[k] = (c0[k] + cell[k] + 0.5) * coarse;
    if (q.r[k] == 0) continue;
    const double t = (mid[k] - q.o[k]) * q.inv[k];
    if (t > t_a && t < t_b) cuts[nc++] = t;
  }
  for (int i = 2; i < nc; ++i) {  // at most three cuts
    for (int j = i; j > 1 && cuts[j] < cuts[j - 1]; --j) std::swap(cuts[j], cuts[j - 1]);
  }
  cuts[nc] = t_b;
  for (int s = 0; s < nc; ++s) {
    const double a = cuts[s], b = cuts[s + 1];
    if (b <= q.t_skip) continue;
    const double tm = 0.5 * (a + b);
    int bit = 0;
    for (int k = 0; k < 3; ++k) bit |= (q.o[k] + tm * q.r[k] >= mid[k] ? 1 : 0) << k;
    if (!(mask & (1u << bit))) continue;
    const double hit = castSegment(q, a, b, idx);
    if (hit >= 0) return hit;
  }
  return -1;
}

// A 3D-DDA over the coarse cells that leaps across boxes of empty cells.
double OccupancyMap::Impl::cast(Ray& q) const {
  const double C = coarse;
  double t0 = 0, t1 = q.limit;
  for (int k = 0; k < 3; ++k) {
    const double lo = c0[k] * C, hi = (c0[k] + n[k]) * C;
    if (q.r[k] == 0) {
      if (q.o[k] < lo || q.o[k] >= hi) return q.limit;
      continue;
    }
    const double ta = (lo - q.o[k]) * q.inv[k], tb = (hi - q.o[k]) * q.inv[k];
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
  }
  if (t0 >= t1) return q.limit;
  int cell[3], step[3];
  double t_next[3], t_delta[3];
  const std::ptrdiff_t stride[3] = {1, n[0], static_cast<std::ptrdiff_t>(n[0]) * n[1]};
  // Entry cell and the t at which the ray leaves it along each axis.
  auto place = [&] {
    for (int k = 0; k < 3; ++k) {
      if (q.r[k] == 0) continue;
      t_next[k] = ((c0[k] + cell[k] + (step[k] > 0 ? 1 : 0)) * C - q.o[k]) * q.inv[k];
    }
  };
  for (int k = 0; k < 3; ++k) {
    const double p = q.o[k] + t0 * q.r[k];
    cell[k] = std::clamp(static_cast<int>(std::floor(p / C)) - c0[k], 0, n[k] - 1);
    step[k] = q.r[k] > 0 ? 1 : (q.r[k] < 0 ? -1 : 0);
    t_delta[k] = step[k] != 0 ? C * std::abs(q.inv[k]) : std::numeric_limits<double>::infinity();
    t_next[k] = std::numeric_limits<double>::infinity();
  }
  place();
  std::ptrdiff_t idx = cell[0] * stride[0] + cell[1] * stride[1] + cell[2] * stride[2];
  double t_in = t0;
  // Each step leaves a box of cells through one face, so a ray crosses at most the grid's
  // three extents in cells (plus slack for rounding at shared edges).
  const int max_steps = 2 * (n[0] + n[1] + n[2]) + 8;
  for (int steps = 0; steps < max_steps && t_in < t1; ++steps) {
    const int d = dist[static_cast<std::size_t>(idx)];
    if (d >= kLeap) {
      // Every cell within d - 1 of this one is empty: leave that box in one step.
      const int reach = d - 1;
      double t_exit = std::numeric_limits<double>::infinity();
      int axis = 0;
      for (int k = 0; k < 3; ++k) {
        if (step[k] == 0) continue;
        const int face = step[k] > 0 ? cell[k] + reach + 1 : cell[k] - reach;
        const double t = ((c0[k] + face) * C - q.o[k]) * q.inv[k];
        if (t < t_exit) {
          t_exit = t;
          axis = k;
        }
      }
      if (t_exit >= t1) break;
      t_in = t_exit;
      for (int k = 0; k < 3; ++k) {
        if (k == axis) {
          cell[k] += step[k] * (reach + 1);
        } else {
          const int c = static_cast<int>(std::floor((q.o[k] + t_in * q.r[k]) / C)) - c0[k];
          cell[k] = std::clamp(c, cell[k] - reach, cell[k] + reach);
        }
      }
      if (cell[axis] < 0 || cell[axis] >= n[axis]) break;
      for (int k = 0; k < 3; ++k) cell[k] = std::clamp(cell[k], 0, n[k] - 1);
      place();
      idx = cell[0] * stride[0] + cell[1] * stride[1] + cell[2] * stride[2];
      continue;
    }
    const int axis =
        t_next[0] < t_next[1] ? (t_next[0] < t_next[2] ? 0 : 2) : (t_next[1] < t_next[2] ? 1 : 2);
    const double t_out = std::min(t_next[axis], t1);
    if (d == 0) {
      const double hit =
          castCell(q, std::max(0.0, t_in - 1e-6), t_out, static_cast<std::size_t>(idx), cell);
      if (hit >= 0) return hit;
    }
    if (t_next[axis] >= t1) break;
    t_in = t_out;
    cell[axis] += step[axis];
    if (cell[axis] < 0 || cell[axis] >= n[axis]) break;
    t_next[axis] += t_delta[axis];
    idx += step[axis] * stride[axis];
  }
  return q.limit;
}

double OccupancyMap::castRay(Vec3 origin, Vec3 ray, double max_t) const {
  if (!(norm(ray) > 0)) return max_t;
  double limit = max_t;
  if (ray.z < 0) limit = std::min(limit, std::max(0.0, origin.z) / -ray.z);  // the ground
  if (impl_->dist.empty()) return limit;
  Impl::Ray q(origin, ray, limit, config_.refine_hits);
  return impl_->cast(q);
}

DepthImage OccupancyMap::castDepthImage(const worlds::Pose& pose,
                                        const worlds::Camera& camera) const {
  DepthImage img;
  img.width = camera.width();
  img.height = camera.height();
  img.depth.resize(static_cast<std::size_t>(img.width) * img.height);
  const double max_range = camera.config().max_range;
  // Camera::pixelRay's own formula with the axes computed once per image.
  const worlds::Camera::Axes axes = camera.axes(pose);
  std::vector<Vec3> across(static_cast<std::size_t>(img.width));
  for (int u = 0; u < img.width; ++u) {
    across[static_cast<std::size_t>(u)] = ((u + 0.5 - camera.cx()) / camera.fx()) * axes.right;
  }
  auto rows = [&](int v0, int v1) {
    for (int v = v0; v < v1; ++v) {
      const Vec3 down = ((v + 0.5 - camera.cy()) / camera.fy()) * axes.up;
      for (int u = 0; u < img.width; ++u) {
        // The ray's component along the axis is 1, so t is the depth and max_range holds
        // along the axis whatever the pixel.
        const Vec3 ray = axes.forward + across[static_cast<std::size_t>(u)] - down;
        img.depth[static_cast<std::size_t>(v) * img.width + u] =
            static_cast<float>(castRay(pose.position, ray, max_range));
      }
    }
  };
  // Every pixel is cast on its own, so splitting the rows among threads gives the same image.
  const int threads = std::clamp(config_.threads, 1, std::max(1, img.height));
  if (threads == 1) {
    rows(0, img.height);
  } else {
    std::vector<std::thread> pool;
    for (int i = 1; i < threads; ++i) {
      pool.emplace_back(rows, img.height * i / threads, img.height * (i + 1) / threads);
    }
    rows(0, img.height / threads);
    for (auto& t : pool) t.join();
  }
  return img;
}

DepthImage OccupancyMap::castDepthImage(const worlds::Pose& pose,
                                        const worlds::CameraConfig& camera) const {
  return castDepthImage(pose, worlds::Camera(camera));
}

}  // namespace fsd::sim
