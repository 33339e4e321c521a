// Occupancy and ray-cast depth: an OctoMap OcTree built from the worlds/ primitives by marking
// the voxels of their surfaces (not by inserting rays), and depth images cast through the
// worlds/ camera: depth along the optical axis, the ground plane z = 0 included exactly,
// `max_range` where nothing is in range. OctoMap stays behind this interface (pimpl).
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config_range.h"
#include "worlds/camera.h"
#include "worlds/geometry.h"

namespace fsd::worlds {
struct World;
}

namespace fsd::sim {

// A depth image: row-major floats, metres along the optical axis, row 0 at the top.
struct DepthImage {
  int width = 0, height = 0;
  std::vector<float> depth;
  float at(int u, int v) const { return depth[static_cast<std::size_t>(v) * width + u]; }
};

struct OccupancyConfig {
  double resolution_m = 1;
  // Refine each octree hit with the exact primitives near it, so that depth is exact where a
  // primitive is hit and off by at most a voxel elsewhere; off gives the raw voxel-face depth.
  bool refine_hits = true;
  // Threads per depth image (rows split among them; the image is the same whatever the count).
  int threads = 1;
};

// The occupancy tree's limits (docs/internals/sim.md, "Budgets", has the reasons): a voxel from
// 1 cm to 10 m; OctoMap's 16-bit keys reach 32,768 voxels from the origin each way, and the
// build marks one voxel beyond a surface and keeps one for float rounding, so every primitive
// must lie within kOctreeReachVoxels x the resolution of the origin on every axis; and what the
// build would allocate, estimated before it allocates anything.
inline constexpr double kMinResolutionM = 0.01;
inline constexpr double kMaxResolutionM = 10;
inline constexpr int kOctreeReachVoxels = 32766;
// 3 x the 32.5 M voxels of the largest city the generator makes (downtown, 3 km) at 1 m; about
// 80 bytes each at the build's peak, so up to ~8 GB.
inline constexpr double kMaxSurfaceVoxels = 100e6;
// The ray walk's dense grid of 4-voxel cells over the primitives' box, 6 bytes a cell: 1.5 GB.
// The 3 km downtown at 1 m takes 24 M.
inline constexpr double kMaxCoarseCells = 256e6;

// The first value outside its range (resolution_m from kMinResolutionM to kMaxResolutionM,
// threads from 1 to 64), or nullopt; OccupancyMap refuses such a config.
std::optional<RangeProblem> findProblem(const OccupancyConfig& config);

// What the tree of these primitives would cost at this resolution, from their sizes alone.
struct OccupancyEstimate {
  // The voxels their surfaces pass through, counted per primitive (shared voxels twice): what
  // the build's key list holds before duplicates go, and an upper estimate of the tree's leaves.
  double surface_voxels = 0;
  double coarse_cells = 0;
};
OccupancyEstimate estimateOccupancy(const std::vector<worlds::Primitive>& primitives,
                                    double resolution_m);

// Throws fsd::Error, one line saying the limit, when the config is out of range, a primitive
// lies beyond the octree's reach at this resolution (naming its building: by id when `world`
// is given, always by /buildings/N), or the estimate is over budget; each says what resolution
// would do. OccupancyMap runs it before allocating; the simulator runs it before building
// anything.
void checkOccupancy(const std::vector<worlds::Primitive>& primitives, const OccupancyConfig& config,
                    const worlds::World* world = nullptr);

class OccupancyMap {
 public:
  using Config = OccupancyConfig;

  // Refuses what checkOccupancy refuses; `world`, when given, names the buildings in its errors.
  OccupancyMap(const std::vector<worlds::Primitive>& primitives, Config config = {},
               const worlds::World* world = nullptr);
  ~OccupancyMap();
  OccupancyMap(const OccupancyMap&) = delete;
  OccupancyMap& operator=(const OccupancyMap&) = delete;

  const Config& config() const { return config_; }
  std::size_t occupiedLeaves() const;
  std::size_t memoryBytes() const;  // the tree's own estimate plus the ray-skipping grids

  // Depth along the camera's axis for every pixel (thread-safe: castRay is const).
  DepthImage castDepthImage(const worlds::Pose& pose, const worlds::CameraConfig& camera) const;
  DepthImage castDepthImage(const worlds::Pose& pose, const worlds::Camera& camera) const;
  // Distance along `ray` (in units of |ray|) to the first occupied voxel or the ground, capped at
  // `max_t`; max_t when nothing is hit.
  double castRay(worlds::Vec3 origin, worlds::Vec3 ray, double max_t) const;

  // Writes the tree in OctoMap's binary format (.bt, for octovis), atomically.
  void writeBinary(const std::string& path) const;

 private:
  struct Impl;
  Config config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fsd::sim
