// Internal to the city generator, not a public header: a jittered street grid, the blocks
// between its streets and the lots a block is split into.
#pragma once

#include <initializer_list>
#include <vector>

#include "worlds/detail/generator_city.h"

namespace fsd::worlds::gen {

// Streets on a jittered grid: centre lines across the whole city, widths from `widths`.
struct StreetGrid {
  std::vector<double> xs, xw, ys, yw;  // centre lines and widths
};
StreetGrid makeStreetGrid(City& city, double gapLo, double gapHi, double yLo,
                          std::initializer_list<double> widths);
// The blocks between the grid's streets (and the city edge / `yLo`), shrunk by the margin.
std::vector<Rect> blocksOf(const City& city, const StreetGrid& grid, double yLo);
// Guillotine split of a block into lots no side longer than maxSide, `gap` between lots.
std::vector<Rect> splitLots(Rng& rng, const Rect& block, double maxSide, double minSide,
                            double gap);

}  // namespace fsd::worlds::gen
