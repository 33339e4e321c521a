#include "sim/occupancy.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

#include "sim/clearance.h"
#include "worlds/error.h"
#include "worlds/files.h"

namespace fsd::sim {

using worlds::Primitive;
using worlds::Vec3;

namespace {
// Hits this close behind the voxel entry are taken as the voxel's own surface (in voxels).
constexpr double kRefineWindowVoxels = 2.5;
// A cast re-starts this many times past voxels that only graze a primitive's bounds.
constexpr int kMaxRecasts = 16;
// Voxels per coarse cell edge (a power of two keeps the cells aligned with OctoMap's voxels).
constexpr int kCoarse = 4;

octomap::point3d pt(Vec3 v) { return octomap::point3d(float(v.x), float(v.y), float(v.z)); }

// Where the ray o + t r enters and leaves the axis-aligned cube of half size h around c
// (entry clamped to t >= 0).
std::pair<double, double> cubeSpan(Vec3 o, Vec3 r, Vec3 c, double h) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  const double oc[3] = {o.x - c.x, o.y - c.y, o.z - c.z}, rd[3] = {r.x, r.y, r.z};
  for (int k = 0; k < 3; ++k) {
    if (rd[k] == 0) continue;
    const double ta = (-h - oc[k]) / rd[k], tb = (h - oc[k]) / rd[k];
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
  }
  return {t0, std::max(t0, t1)};
}
}  // namespace

struct OccupancyMap::Impl {
  octomap::OcTree tree;
  std::vector<Primitive> primitives;
  PrimitiveGrid grid;
  // Coarse cells of kCoarse x kCoarse x kCoarse voxels, aligned with the voxels, flagged when
  // they hold an occupied voxel: rays stride through empty space a coarse cell at a time and
  // ask the octree only inside flagged cells (a voxel-by-voxel walk of 100 m of empty street
  // costs ~10 us a ray).
  double coarse = 0;
  int cx0 = 0, cy0 = 0, cz0 = 0, cnx = 0, cny = 0, cnz = 0;
  std::vector<unsigned char> flags;
  explicit Impl(double res) : tree(res) {}

  void initCoarse(const std::vector<Primitive>& prims, double res) {
    coarse = kCoarse * res;
    if (prims.empty()) return;
    const worlds::Aabb b = worlds::boundsOf(prims);
    cx0 = static_cast<int>(std::floor((b.min.x - 2 * res) / coarse));
    cy0 = static_cast<int>(std::floor((b.min.y - 2 * res) / coarse));
    cz0 = static_cast<int>(std::floor((b.min.z - 2 * res) / coarse));
    cnx = static_cast<int>(std::floor((b.max.x + 2 * res) / coarse)) - cx0 + 1;
    cny = static_cast<int>(std::floor((b.max.y + 2 * res) / coarse)) - cy0 + 1;
    cnz = static_cast<int>(std::floor((b.max.z + 2 * res) / coarse)) - cz0 + 1;
    flags.assign(static_cast<std::size_t>(cnx) * cny * cnz, 0);
  }
  std::size_t coarseIndex(int ix, int iy, int iz) const {
    return (static_cast<std::size_t>(iz) * cny + iy) * cnx + ix;
  }
  void markCoarse(const octomap::point3d& c) {
    const int ix = static_cast<int>(std::floor(c.x() / coarse)) - cx0;
    const int iy = static_cast<int>(std::floor(c.y() / coarse)) - cy0;
    const int iz = static_cast<int>(std::floor(c.z() / coarse)) - cz0;
    if (ix >= 0 && iy >= 0 && iz >= 0 && ix < cnx && iy < cny && iz < cnz) {
      flags[coarseIndex(ix, iy, iz)] = 1;
    }
  }

  // Marks the voxels along the primitive's surface (centres within a band of it, on either
  // side): rays walk the tree voxel by voxel, so a closed shell stops them, and a solid fill
  // would cost a voxel per cubic metre for nothing. Exact depths come from the refinement.
  void mark(const Primitive& p, double res) {
    const worlds::Aabb b = worlds::boundsOf(p);
    // Each step of a ray's voxel walk moves the voxel centre by one voxel, which changes the
    // signed distance by at most a voxel, so no walk from outside to inside jumps the band
    // |sd| <= res / 2. Primitives thinner than a voxel (trunks, thin walls) may never have a
    // centre inside them; they get the band of every voxel they can touch, half a diagonal.
    const double thinnest = std::min({b.max.x - b.min.x, b.max.y - b.min.y, b.max.z - b.min.z});
    const double band = thinnest < 2 * res ? 0.5 * res * std::sqrt(3.0) : 0.5 * res;
    const octomap::OcTreeKey k0 = tree.coordToKey(pt(b.min - Vec3{res, res, res}));
    const octomap::OcTreeKey k1 = tree.coordToKey(pt(b.max + Vec3{res, res, res}));
    octomap::OcTreeKey k;
    for (unsigned x = k0[0]; x <= k1[0]; ++x) {
      k[0] = static_cast<octomap::key_type>(x);
      for (unsigned y = k0[1]; y <= k1[1]; ++y) {
        k[1] = static_cast<octomap::key_type>(y);
        for (unsigned z = k0[2]; z <= k1[2];) {
          k[2] = static_cast<octomap::key_type>(z);
          const octomap::point3d c = tree.keyToCoord(k);
          const double sd = worlds::signedDistance(p, {c.x(), c.y(), c.z()});
          const double off = std::abs(sd) - band;
          if (off <= 0) {
            tree.updateNode(k, true, true);
            markCoarse(c);
            ++z;
          } else {
            // The distance changes by at most a voxel per voxel, so the next `off` voxels up
            // the column are still outside the band.
            z += std::max(1u, static_cast<unsigned>(off / res));
          }
        }
      }
    }
  }
};

OccupancyMap::OccupancyMap(const std::vector<Primitive>& primitives, Config config)
    : config_(config) {
  if (!(config_.resolution_m > 0)) {
    throw Error("octree resolution: expected a positive number of metres, got " +
                std::to_string(config_.resolution_m));
  }
  const double res = config_.resolution_m;
  impl_ = std::make_unique<Impl>(res);
  impl_->primitives = primitives;
  impl_->grid = PrimitiveGrid(primitives, 16, 4 * res);
  impl_->initCoarse(primitives, res);
  for (const Primitive& p : primitives) impl_->mark(p, res);
  impl_->tree.updateInnerOccupancy();
  impl_->tree.prune();
}

OccupancyMap::~OccupancyMap() = default;

std::size_t OccupancyMap::occupiedLeaves() const {
  std::size_t n = 0;
  for (auto it = impl_->tree.begin_leafs(); it != impl_->tree.end_leafs(); ++it) {
    if (impl_->tree.isNodeOccupied(*it)) ++n;
  }
  return n;
}

std::size_t OccupancyMap::memoryBytes() const { return impl_->tree.memoryUsage(); }

// The first surface along origin + t ray for t in [t_a, t_b] (the octree walk, refined by the
// exact primitives near the voxel it stops at); nullopt when there is none.
std::optional<double> OccupancyMap::castSegment(Vec3 origin, Vec3 ray, double t_a, double t_b,
                                                double limit) const {
  const double rn = norm(ray);
  const double res = config_.resolution_m;
  const octomap::point3d dir = pt(ray);
  double t_from = t_a;
  for (int attempt = 0; attempt <= kMaxRecasts; ++attempt) {
    const Vec3 o = origin + t_from * ray;
    octomap::point3d end;
    const double range = (std::min(t_b, limit) - t_from) * rn;
    if (range <= 0) return std::nullopt;
    if (!impl_->tree.castRay(pt(o), dir, end, true, range)) return std::nullopt;
    const Vec3 c{end.x(), end.y(), end.z()};
    const auto span = cubeSpan(o, ray, c, 0.5 * res);
    const double t_voxel = t_from + span.first;
    if (t_voxel >= limit) return std::nullopt;
    if (!config_.refine_hits || attempt == kMaxRecasts) return t_voxel;
    // The exact surface lies in or just behind this voxel: ask the primitives near it.
    const Vec3 at = origin + t_voxel * ray;
    const double window = t_voxel + kRefineWindowVoxels * res * std::sqrt(3.0) / rn;
    double best = std::numeric_limits<double>::infinity();
    for (int i : impl_->grid.at(at.x, at.y)) {
      const auto t = worlds::intersectRay(impl_->primitives[static_cast<std::size_t>(i)], origin,
                                          ray, std::min(window, limit));
      if (t && *t < best) best = *t;
    }
    if (best <= window) return std::min(best, limit);
    // Only the band around a surface was crossed, not the surface: go on past this voxel.
    t_from += span.second + 1e-6 / rn;
  }
  return std::nullopt;
}

double OccupancyMap::castRay(Vec3 origin, Vec3 ray, double max_t) const {
  if (!(norm(ray) > 0)) return max_t;
  double limit = max_t;
  if (ray.z < 0) limit = std::min(limit, std::max(0.0, origin.z) / -ray.z);  // the ground
  const Impl& m = *impl_;
  if (m.flags.empty()) return limit;
  // Amanatides-Woo walk over the coarse cells, clipped to their box.
  const double o[3] = {origin.x, origin.y, origin.z}, r[3] = {ray.x, ray.y, ray.z};
  const int c0[3] = {m.cx0, m.cy0, m.cz0}, n[3] = {m.cnx, m.cny, m.cnz};
  double t0 = 0, t1 = limit;
  for (int k = 0; k < 3; ++k) {
    const double lo = c0[k] * m.coarse, hi = (c0[k] + n[k]) * m.coarse;
    if (r[k] == 0) {
      if (o[k] < lo || o[k] >= hi) return limit;
      continue;
    }
    const double ta = (lo - o[k]) / r[k], tb = (hi - o[k]) / r[k];
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
  }
  if (t0 >= t1) return limit;
  int cell[3], step[3];
  double t_next[3], t_delta[3];
  for (int k = 0; k < 3; ++k) {
    const double p = o[k] + t0 * r[k];
    cell[k] = std::clamp(static_cast<int>(std::floor(p / m.coarse)) - c0[k], 0, n[k] - 1);
    if (r[k] > 0) {
      step[k] = 1;
      t_next[k] = ((c0[k] + cell[k] + 1) * m.coarse - o[k]) / r[k];
      t_delta[k] = m.coarse / r[k];
    } else if (r[k] < 0) {
      step[k] = -1;
      t_next[k] = ((c0[k] + cell[k]) * m.coarse - o[k]) / r[k];
      t_delta[k] = -m.coarse / r[k];
    } else {
      step[k] = 0;
      t_next[k] = t_delta[k] = std::numeric_limits<double>::infinity();
    }
  }
  double t_in = t0;
  while (t_in < t1) {
    const int axis = t_next[0] < t_next[1] ? (t_next[0] < t_next[2] ? 0 : 2)
                                           : (t_next[1] < t_next[2] ? 1 : 2);
    const double t_out = std::min(t_next[axis], t1);
    if (m.flags[m.coarseIndex(cell[0], cell[1], cell[2])]) {
      // A little past the cell's exit, so that a voxel straddling the boundary is not missed.
      const double pad = config_.resolution_m / norm(ray);
      if (auto hit = castSegment(origin, ray, std::max(0.0, t_in - 1e-6), t_out + pad, limit)) {
        return *hit;
      }
    }
    t_in = t_out;
    cell[axis] += step[axis];
    if (cell[axis] < 0 || cell[axis] >= n[axis]) break;
    t_next[axis] += t_delta[axis];
  }
  return limit;
}

DepthImage OccupancyMap::castDepthImage(const worlds::Pose& pose, const worlds::Camera& camera) const {
  DepthImage img;
  img.width = camera.width();
  img.height = camera.height();
  img.depth.resize(static_cast<std::size_t>(img.width) * img.height);
  const double max_range = camera.config().max_range;
  for (int v = 0; v < img.height; ++v) {
    for (int u = 0; u < img.width; ++u) {
      // The ray's component along the axis is 1, so t is the depth and max_range holds along
      // the axis whatever the pixel.
      const Vec3 ray = camera.pixelRay(pose, u, v);
      img.depth[static_cast<std::size_t>(v) * img.width + u] =
          static_cast<float>(castRay(pose.position, ray, max_range));
    }
  }
  return img;
}

DepthImage OccupancyMap::castDepthImage(const worlds::Pose& pose,
                                        const worlds::CameraConfig& camera) const {
  return castDepthImage(pose, worlds::Camera(camera));
}

void OccupancyMap::writeBinary(const std::string& path) const {
  std::ostringstream out;
  if (!impl_->tree.writeBinaryConst(out)) throw Error(path + ": could not encode the octree");
  writeFileAtomic(path, out.str());
}

}  // namespace fsd::sim
