// The occupancy tree's budget: what a build would allocate, estimated from the primitives'
// sizes before anything is allocated, and the checks that refuse what would not fit (an octree
// too fine, too large, or reaching beyond OctoMap's keys) with a one-line error.
#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"
#include "core/text.h"
#include "sim/detail/occupancy_impl.h"
#include "sim/occupancy.h"
#include "worlds/world.h"

namespace fsd::sim {

using worlds::Primitive;
using worlds::PrimitiveKind;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kCoarseVoxels = detail::kCoarse;

std::string g(double v) {
  return format("%g", v);
}

// A count for people: "632 M".
std::string millions(double v) {
  return format("%.3g M", v / 1e6);
}

// The advice for a resolution of at least v, rounded up to 3 digits so that it is enough.
std::string atLeast(double v) {
  if (!(v <= kMaxResolutionM)) {
    return "no resolution up to " + g(kMaxResolutionM) + " m fits: make the world smaller";
  }
  const double scale = std::pow(10.0, std::floor(std::log10(v)) - 2);
  return format("use a resolution of at least %.3g m", std::ceil(v / scale - 1e-9) * scale);
}

// The build marks the voxels whose centres lie in a band around the surface: `inner` voxels
// deep inside (the primitive's widest face slab) and h(n) = (|nx| + |ny| + |nz|) / 2 outside
// (sim/occupancy_build.cpp). So a face of area A marks about A / res^2 x (inner + h) voxels,
// and each edge adds about a voxel per voxel of its length where the bands of two faces fan out.
double surfaceVoxels(const Primitive& p, double res) {
  double face = 0;  // sum of face area x band depth, in m^2 x voxels
  double edges = 0;
  switch (p.kind) {
    case PrimitiveKind::Box: {
      const double inner = 0.5 * (std::abs(std::cos(p.yaw)) + std::abs(std::sin(p.yaw)));
      const double w = 2 * p.half.x, d = 2 * p.half.y, h = 2 * p.half.z;
      face = 2 * w * d * (inner + 0.5) + 2 * (w + d) * h * (2 * inner);
      edges = 4 * (w + d + h);
      break;
    }
    case PrimitiveKind::Cylinder: {
      const double inner = 0.5 * std::sqrt(2.0), r = p.radius, h = 2 * p.half_height;
      face = 2 * kPi * r * r * (inner + 0.5) + 2 * kPi * r * h * (inner + 2 / kPi);
      edges = 4 * kPi * r;
      break;
    }
    case PrimitiveKind::Sphere:
      face = 4 * kPi * p.radius * p.radius * (0.5 * std::sqrt(3.0) + 0.75);
      break;
    case PrimitiveKind::Frustum: {
      // Any face's band is at most sqrt(3) / 2 voxels on either side.
      const double band = std::sqrt(3.0);
      const double h = p.height;
      if (p.round) {
        const double r0 = p.bottom_radius, r1 = p.top_radius;
        face = (kPi * (r0 * r0 + r1 * r1) + kPi * (r0 + r1) * std::hypot(h, r0 - r1)) * band;
        edges = 2 * kPi * (r0 + r1);
      } else {
        const worlds::Vec2 b = p.bottom_half, t = p.top_half;
        const double area = 4 * (b.x * b.y + t.x * t.y) +
                            2 * (b.y + t.y) * std::hypot(h, b.x - t.x) +
                            2 * (b.x + t.x) * std::hypot(h, b.y - t.y);
        face = area * band;
        edges = 4 * (b.x + b.y + t.x + t.y) + 4 * std::hypot(h, std::hypot(b.x - t.x, b.y - t.y));
      }
      break;
    }
  }
  const double estimate = face / (res * res) + edges / res + 8;
  // Never more than the voxels of the box the build walks (the bounds grown by a voxel).
  const worlds::Aabb a = worlds::boundsOf(p);
  const double walked = ((a.max.x - a.min.x) / res + 3) * ((a.max.y - a.min.y) / res + 3) *
                        ((a.max.z - a.min.z) / res + 3);
  return std::min(estimate, walked);
}

// The farthest a primitive reaches from the origin on any axis, and on which.
double reachOf(const Primitive& p, char* axis) {
  const worlds::Aabb b = worlds::boundsOf(p);
  const double v[6] = {-b.min.x, b.max.x, -b.min.y, b.max.y, -b.min.z, b.max.z};
  const int k = static_cast<int>(std::max_element(v, v + 6) - v);
  *axis = "xyz"[k / 2];
  return v[k];
}

std::string buildingName(int index, const worlds::World* world) {
  std::string s = "/buildings/" + std::to_string(index);
  if (world && index >= 0 && static_cast<std::size_t>(index) < world->buildings.size()) {
    s += " (\"" + world->buildings[static_cast<std::size_t>(index)].id + "\")";
  }
  return s;
}

}  // namespace

std::optional<RangeProblem> findProblem(const OccupancyConfig& c) {
  if (auto p = rangeProblem("resolution_m", c.resolution_m, kMinResolutionM, kMaxResolutionM,
                            "metres")) {
    return p;
  }
  return rangeProblem("threads", c.threads, 1, 64, "threads");
}

OccupancyEstimate estimateOccupancy(const std::vector<Primitive>& primitives, double res) {
  OccupancyEstimate e;
  if (primitives.empty()) return e;
  for (const Primitive& p : primitives) e.surface_voxels += surfaceVoxels(p, res);
  // The build's grid spans the coarse cells of the keys it walks: the bounds grown by a voxel.
  const worlds::Aabb all = worlds::boundsOf(primitives);
  const double lo[3] = {all.min.x, all.min.y, all.min.z}, hi[3] = {all.max.x, all.max.y, all.max.z};
  e.coarse_cells = 1;
  for (int a = 0; a < 3; ++a) {
    const double c0 = std::floor((std::floor(lo[a] / res) - 1) / kCoarseVoxels);
    const double c1 = std::floor((std::floor(hi[a] / res) + 1) / kCoarseVoxels);
    e.coarse_cells *= c1 - c0 + 1;
  }
  return e;
}

void checkOccupancy(const std::vector<Primitive>& primitives, const OccupancyConfig& config,
                    const worlds::World* world) {
  if (const auto p = findProblem(config)) throwRangeProblem("octree", *p);
  const double res = config.resolution_m;
  const double reach = kOctreeReachVoxels * res;
  const std::string at = "octree at " + g(res) + " m: ";
  for (const Primitive& p : primitives) {
    char axis = 'x';
    const double r = reachOf(p, &axis);
    if (!(r <= reach)) {
      // Its voxels' keys would wrap around: the building would collide but be missing from
      // the tree (depth reading "nothing in range" through it).
      throw Error(at + buildingName(p.building, world) + " reaches " + g(r) +
                  " m from the origin on " + axis + ", beyond the octree's reach of " + g(reach) +
                  " m (OctoMap's 16-bit keys: " + std::to_string(kOctreeReachVoxels) +
                  " voxels each way); " + atLeast(r / kOctreeReachVoxels) +
                  ", or move the world nearer the origin");
    }
  }
  const OccupancyEstimate e = estimateOccupancy(primitives, res);
  if (!(e.surface_voxels <= kMaxSurfaceVoxels)) {
    // Surface voxels go as 1 / res^2.
    throw Error(at + "expected at most " + millions(kMaxSurfaceVoxels) +
                " surface voxels (the octree's budget, ~8 GB), got an estimated " +
                millions(e.surface_voxels) + "; " +
                atLeast(res * std::sqrt(e.surface_voxels / kMaxSurfaceVoxels)));
  }
  if (!(e.coarse_cells <= kMaxCoarseCells)) {
    // Cells go as 1 / res^3.
    throw Error(at + "expected at most " + millions(kMaxCoarseCells) +
                " cells in the ray walk's grid over the buildings' box (its budget, 1.5 GB), "
                "got " +
                millions(e.coarse_cells) + "; " +
                atLeast(res * std::cbrt(e.coarse_cells / kMaxCoarseCells)) +
                ", or keep the buildings closer together");
  }
}

}  // namespace fsd::sim
