// Order statistics of measured figures (latency tables, bench parameters): one definition, so
// that a p95 means the same in every file that prints one.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace fsd {

// The nearest-rank quantile: the smallest value with at least a fraction q (0..1) of the values
// at or below it; 0 for no values.
inline double nearestRankQuantile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const std::size_t rank = std::size_t(std::ceil(q * double(values.size())));
  return values[std::min(values.size() - 1, rank == 0 ? 0 : rank - 1)];
}

}  // namespace fsd
