// Occupancy and ray-cast depth: an OctoMap OcTree built from the worlds/ primitives by marking
// the voxels of their surfaces (not by inserting rays), and depth images cast through the
// worlds/ camera: depth along the optical axis, the ground plane z = 0 included exactly,
// `max_range` where nothing is in range. OctoMap stays behind this interface (pimpl).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "worlds/camera.h"
#include "worlds/geometry.h"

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

class OccupancyMap {
 public:
  using Config = OccupancyConfig;

  OccupancyMap(const std::vector<worlds::Primitive>& primitives, Config config = {});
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
