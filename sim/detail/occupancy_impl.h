// Internal to sim/: the occupancy map's state, shared by its two halves, the build
// (sim/occupancy_build.cpp: surface voxels, the tree, the coarse cells and their lists) and the
// ray walk (sim/occupancy_rays.cpp). Not a public header: it pulls in OctoMap.
#pragma once

// OctoMap's template code, compiled in our files, prints progress on stderr unless this is set
// (in builds without NDEBUG); a command's stderr is for its errors and warnings.
#ifndef OCTOMAP_NODEBUGOUT
#define OCTOMAP_NODEBUGOUT
#endif
#include <octomap/OcTree.h>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "sim/occupancy.h"

namespace fsd::sim {

namespace detail {
// Voxels per coarse cell edge (a power of two keeps the cells aligned with OctoMap's voxels):
// the build's grid and the budget's estimate of it.
constexpr int kCoarse = 4;
// Hits this close behind the voxel entry are taken as the voxel's own surface (in voxels): the
// build's primitive lists reach that far, and the ray walk looks that far.
constexpr double kRefineWindowVoxels = 2.5;

inline octomap::point3d pt(worlds::Vec3 v) {
  return octomap::point3d(float(v.x), float(v.y), float(v.z));
}
}  // namespace detail

struct OccupancyMap::Impl {
  octomap::OcTree tree;
  double res;
  std::vector<worlds::Primitive> primitives;
  // Coarse cells of kCoarse^3 voxels, aligned with the voxels, over the occupied voxels' box:
  // `dist` is the Chebyshev distance (in cells, capped at kFar) to the nearest cell holding an
  // occupied voxel (0 for such a cell), so a ray leaps over empty space a whole empty box at a
  // time; `octants` says which octants of a cell hold occupied voxels, so that the voxel walk
  // (occupancy_rays.cpp) enters only those (a voxel-by-voxel walk of 100 m of empty street
  // costs ~10 us).
  double coarse = 0;
  int c0[3] = {0, 0, 0}, n[3] = {0, 0, 0};
  std::vector<std::uint8_t> dist, octants;
  // Per coarse cell, the primitives whose bounds come within a refinement window of it (CSR):
  // the exact surface behind a voxel hit is looked for among these only.
  std::vector<std::uint32_t> first;
  std::vector<std::uint32_t> owners;
  explicit Impl(double r) : tree(r), res(r) {}

  std::size_t index(const int c[3]) const {
    return (static_cast<std::size_t>(c[2]) * n[1] + c[1]) * n[0] + c[0];
  }

  // The build (sim/occupancy_build.cpp).
  void build(const std::vector<worlds::Primitive>& prims);
  void surfaceKeys(const worlds::Primitive& p, std::vector<std::uint64_t>& out) const;
  void grow(octomap::OcTreeNode* node, const std::uint64_t* b, const std::uint64_t* e, int bit,
            float value);
  void distanceField();
  void ownerLists(const std::vector<worlds::Primitive>& prims);

  // The ray walk (sim/occupancy_rays.cpp): one ray being cast, o + t r, t in units of |r|,
  // nothing counted at or past `limit`.
  struct Ray {
    double o[3], r[3], inv[3];
    worlds::Vec3 origin, ray;
    double rn, limit;
    bool refine;
    double t_skip = 0;  // past the last voxel that only grazed a primitive
    Ray(worlds::Vec3 orig, worlds::Vec3 dir, double lim, bool ref)
        : o{orig.x, orig.y, orig.z},
          r{dir.x, dir.y, dir.z},
          origin(orig),
          ray(dir),
          rn(norm(dir)),
          limit(lim),
          refine(ref) {
      for (int k = 0; k < 3; ++k) {
        inv[k] = r[k] != 0 ? 1 / r[k] : std::numeric_limits<double>::infinity();
      }
    }
  };
  double castSegment(Ray& q, double t_a, double t_b, std::size_t cell) const;
  double castCell(Ray& q, double t_a, double t_b, std::size_t idx, const int cell[3]) const;
  double cast(Ray& q) const;

  std::size_t auxBytes() const {
    return dist.size() + octants.size() + (first.size() + owners.size()) * sizeof(std::uint32_t);
  }
};

}  // namespace fsd::sim
