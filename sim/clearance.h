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

  const std::vector<worlds::Primitive>& primitives() const { return primitives_; }

 private:
  std::vector<worlds::Primitive> primitives_;
  detail::PrimitiveGrid grid_;
};

}  // namespace fsd::sim
