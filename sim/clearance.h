// Clearance: the exact distance from a point to the nearest building primitive (the ground
// excluded), from the worlds/ geometry through a uniform xy grid of primitive bounds — no dense
// distance grid (a DynamicEDT3D grid of a 600 m city takes over 1 GB).
#pragma once

#include <vector>

#include "worlds/geometry.h"

namespace fsd::sim {

// Buckets primitives by the xy cells their bounds (grown by `pad`) overlap.
class PrimitiveGrid {
 public:
  PrimitiveGrid() = default;
  PrimitiveGrid(const std::vector<worlds::Primitive>& primitives, double cell_m, double pad_m = 0);

  bool empty() const { return nx_ == 0; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  double cellSize() const { return cell_; }
  // The cell of a point, clamped into the grid.
  int cellX(double x) const;
  int cellY(double y) const;
  const std::vector<int>& cell(int ix, int iy) const { return cells_[iy * nx_ + ix]; }
  // The primitives whose padded bounds overlap the cell holding (x, y); empty outside the grid.
  const std::vector<int>& at(double x, double y) const;
  // The xy distance from (x, y) to cell (ix, iy)'s rectangle.
  double distanceToCell(double x, double y, int ix, int iy) const;

 private:
  double x0_ = 0, y0_ = 0, cell_ = 1;
  int nx_ = 0, ny_ = 0;
  std::vector<std::vector<int>> cells_;
  std::vector<int> none_;
};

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
  PrimitiveGrid grid_;
};

}  // namespace fsd::sim
