// Clearance: the exact distance from a point to the nearest building primitive (the ground
// excluded), from the worlds/ geometry through a uniform xy grid of primitive bounds — no dense
// distance grid (a DynamicEDT3D grid of a 600 m city takes over 1 GB).
#pragma once

#include <vector>

#include "sim/detail/primitive_grid.h"
#include "worlds/geometry.h"

namespace fsd::sim {

struct ClearanceConfig {
  double cell_m = 16;  // about a building's width: few primitives per cell, few cells each
};

class ClearanceIndex {
 public:
  using Config = ClearanceConfig;

  ClearanceIndex() = default;
  explicit ClearanceIndex(std::vector<worlds::Primitive> primitives, Config config = {});

  // Distance from p to the nearest primitive (0 inside one); +infinity with no primitives.
  double clearance(worlds::Vec3 p) const;
  // The same with the index of that primitive (-1 with none).
  double nearest(worlds::Vec3 p, int* primitive) const;

  // The least clearance along the segment a-b (both ends included), exact to 0.1 mm, when it is
  // below `reach`; otherwise some value >= reach (+infinity when nothing is within reach). Each
  // primitive is convex, so the distance to it is a convex function along the segment and a
  // golden-section search finds its minimum; only primitives whose bounds come within `reach`
  // of the segment are searched. With `growth` > 0 the clearance at a + t (b - a) counts
  // growth * t less (still convex): the least margin of a flight that may stray from the
  // segment by up to growth * t (a disturbed move, agent/runtime/shield.h). `at` (optional)
  // receives the point of the minimum and `primitive` its primitive's index (-1 with none
  // within reach).
  double segmentClearance(worlds::Vec3 a, worlds::Vec3 b, double reach, worlds::Vec3* at = nullptr,
                          int* primitive = nullptr, double growth = 0) const;

  const std::vector<worlds::Primitive>& primitives() const { return primitives_; }

 private:
  std::vector<worlds::Primitive> primitives_;
  detail::PrimitiveGrid grid_;
};

}  // namespace fsd::sim
