// Golden-section search: the minimum of a convex (or any unimodal) function on an interval.
// The clearance along a segment (sim/clearance.cpp) and the cross-check's exact distances
// (sim/crosscheck.cpp) minimise the distance to a convex primitive along a line, which is convex.
#pragma once

#include <algorithm>
#include <utility>

namespace fsd {

inline constexpr double kGoldenRatioInverse = 0.6180339887498949;  // (sqrt(5) - 1) / 2

// Shrinks [lo, hi] by the golden ratio, one new evaluation of f per step, until
// (hi - lo) * scale <= tolerance (`scale` turns the parameter into a length, e.g. the segment's);
// returns the better of the last two inner points and its value. The ends themselves are never
// evaluated: a caller that wants them compares f(lo) and f(hi) itself.
template <class F>
std::pair<double, double> goldenSectionMin(F&& f, double lo, double hi, double scale,
                                           double tolerance) {
  double x1 = hi - kGoldenRatioInverse * (hi - lo), x2 = lo + kGoldenRatioInverse * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  while ((hi - lo) * scale > tolerance) {
    if (f1 <= f2) {
      hi = x2, x2 = x1, f2 = f1;
      x1 = hi - kGoldenRatioInverse * (hi - lo), f1 = f(x1);
    } else {
      lo = x1, x1 = x2, f1 = f2;
      x2 = lo + kGoldenRatioInverse * (hi - lo), f2 = f(x2);
    }
  }
  return f1 <= f2 ? std::make_pair(x1, f1) : std::make_pair(x2, f2);
}

}  // namespace fsd
