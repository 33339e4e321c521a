// Internal to sim/ (the clearance index's bucket grid), not a public header: it sits here only
// because ClearanceIndex holds one by value.
#pragma once

#include <vector>

#include "worlds/geometry.h"

namespace fsd::sim::detail {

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

}  // namespace fsd::sim::detail
