// Internal to worlds/ (the generator's placer and the world validation), not a public header:
// footprints bucketed by a uniform grid of square cells, so that an overlap query looks only at
// the footprints near it and a city of n buildings is checked in about n queries, not n^2 / 2
// pair tests.
#pragma once

#include <cstddef>
#include <vector>

#include "worlds/footprint.h"

namespace fsd::worlds::detail {

class FootprintGrid {
 public:
  // Cells of `cell` metres over `area`; footprints reaching beyond it go into the border cells,
  // so they are still found, only less quickly.
  FootprintGrid(const Extent2& area, double cell);
  // The square [lo, hi]^2.
  FootprintGrid(double lo, double hi, double cell) : FootprintGrid({{lo, lo}, {hi, hi}}, cell) {}

  void reserve(std::size_t footprints);
  // Footprints are numbered from 0 in the order they are added.
  void add(Footprint f);
  // Whether `f` overlaps any footprint added (footprintsOverlap, touching does not count).
  bool overlapsAny(const Footprint& f) const;
  // The lowest number of a footprint added that `f` overlaps, or -1.
  long firstOverlap(const Footprint& f) const;

 private:
  template <class Visit>
  bool forEachNear(const Footprint& f, const Extent2& e, Visit visit) const;
  void cellRange(const Extent2& e, int& i0, int& i1, int& j0, int& j1) const;
  double x0_, y0_, cell_;
  int nx_, ny_;
  std::vector<Footprint> prints_;
  std::vector<Extent2> extents_;
  // Each cell's footprints as a list threaded through two arrays (the newest first): a few
  // allocations for the whole grid instead of one per cell, which a world's validation, building
  // the grid once, would mostly spend its time on.
  std::vector<int> head_;          // per cell: its newest entry, or -1
  std::vector<int> next_, owner_;  // per entry: the cell's entry before it, and its footprint
  // Marks the footprints one query has already tested (a footprint sits in every cell it covers).
  mutable std::vector<unsigned> stamp_;
  mutable unsigned tick_ = 0;
};

}  // namespace fsd::worlds::detail
