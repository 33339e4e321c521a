#include "worlds/detail/footprint_grid.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace fsd::worlds::detail {

namespace {
int cellCount(double lo, double hi, double cell) {
  const double n = std::ceil((hi - lo) / cell);
  // A degenerate or inverted area is one cell; callers size `cell` to keep the count small.
  return n >= 1 && n < 1e9 ? static_cast<int>(n) : 1;
}

// Touching or apart (no overlap of positive length on x or y): then no part of one footprint
// reaches into the other, and footprintsOverlap is false whatever its tolerance.
bool extentsApart(const Extent2& a, const Extent2& b) {
  return a.max.x <= b.min.x || b.max.x <= a.min.x || a.max.y <= b.min.y || b.max.y <= a.min.y;
}
}  // namespace

FootprintGrid::FootprintGrid(const Extent2& area, double cell)
    : x0_(area.min.x),
      y0_(area.min.y),
      cell_(cell > 0 ? cell : 1),
      nx_(cellCount(area.min.x, area.max.x, cell_)),
      ny_(cellCount(area.min.y, area.max.y, cell_)) {
  head_.assign(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_), -1);
}

void FootprintGrid::reserve(std::size_t n) {
  prints_.reserve(n);
  extents_.reserve(n);
  stamp_.reserve(n);
  // Most footprints cover a few cells.
  next_.reserve(4 * n);
  owner_.reserve(4 * n);
}

void FootprintGrid::cellRange(const Extent2& e, int& i0, int& i1, int& j0, int& j1) const {
  auto idx = [&](double v, double lo, int n) {
    const double c = std::floor((v - lo) / cell_);
    return c <= 0 ? 0 : c >= n - 1 ? n - 1 : static_cast<int>(c);
  };
  i0 = idx(e.min.x, x0_, nx_);
  i1 = idx(e.max.x, x0_, nx_);
  j0 = idx(e.min.y, y0_, ny_);
  j1 = idx(e.max.y, y0_, ny_);
}

void FootprintGrid::add(Footprint f) {
  const int id = static_cast<int>(prints_.size());
  extents_.push_back(extentOf(f));
  prints_.push_back(std::move(f));
  stamp_.push_back(0);
  int i0, i1, j0, j1;
  cellRange(extents_.back(), i0, i1, j0, j1);
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      int& head = head_[static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_) + i];
      next_.push_back(head);
      owner_.push_back(id);
      head = static_cast<int>(owner_.size()) - 1;
    }
  }
}

// Calls visit(id) for every footprint added that overlaps f, each once, until visit returns
// true; returns whether it did.
template <class Visit>
bool FootprintGrid::forEachNear(const Footprint& f, const Extent2& e, Visit visit) const {
  if (++tick_ == 0) {  // wrapped: stamps of 4 billion queries ago would read as this one's
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    tick_ = 1;
  }
  int i0, i1, j0, j1;
  cellRange(e, i0, i1, j0, j1);
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      const int first = head_[static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_) + i];
      for (int entry = first; entry >= 0; entry = next_[static_cast<std::size_t>(entry)]) {
        const int id = owner_[static_cast<std::size_t>(entry)];
        const auto k = static_cast<std::size_t>(id);
        if (stamp_[k] == tick_) continue;
        stamp_[k] = tick_;
        if (extentsApart(e, extents_[k])) continue;
        if (footprintsOverlap(f, prints_[k]) && visit(id)) return true;
      }
    }
  }
  return false;
}

bool FootprintGrid::overlapsAny(const Footprint& f) const {
  return forEachNear(f, extentOf(f), [](int) { return true; });
}

long FootprintGrid::firstOverlap(const Footprint& f) const {
  long first = -1;
  forEachNear(f, extentOf(f), [&](int id) {
    if (first < 0 || id < first) first = id;
    return false;
  });
  return first;
}

}  // namespace fsd::worlds::detail
