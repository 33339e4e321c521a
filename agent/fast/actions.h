// Actions as the fast system sees them: a continuous vector per chunk step, in physical units,
// [forward_m, yaw_deg, climb_m, stop]; each of the 8 primitives encodes to one vector, and a
// threshold table maps any vector back to a primitive (docs/internals/agent.md, "Action
// vectors"). Normalisation (paper Sec. 3.3, global adaptive normalisation) is per dimension:
// clip to a percentile range, then (x - mean) / std; its inverse at inference.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/extras.h"
#include "sim/actions.h"

namespace fsd::agent::fast {

inline constexpr int kActionDim = 4;
using ActionVector = std::array<double, kActionDim>;
// "forward_m", "yaw_deg", "climb_m", "stop".
const std::array<const char*, kActionDim>& actionDimNames();

// stop = [0, 0, 0, 1]; forward_N = [N, 0, 0, 0]; turn_left / right = [0, +30 / -30, 0, 0];
// ascend / descend = [0, 0, +3 / -3, 0].
ActionVector encodeAction(sim::Action a);

// The threshold table, in physical units:
//   stop >= kStopThreshold                                      -> stop
//   otherwise the largest of max(forward, 0) / 3, |yaw| / 30, |climb| / 3 (ties: that order):
//     forward: < kForward6Threshold -> forward_3, < kForward9Threshold -> forward_6, else forward_9
//     yaw: > 0 -> turn_left, else turn_right;  climb: > 0 -> ascend, else descend
// Each threshold lies halfway between the primitives it separates.
inline constexpr double kStopThreshold = 0.5;
inline constexpr double kForward6Threshold = 4.5;
inline constexpr double kForward9Threshold = 7.5;
inline constexpr double kForwardUnit_m = 3, kYawUnit_deg = 30, kClimbUnit_m = 3;
sim::Action decodeAction(const ActionVector& v);

// Per-dimension statistics. normalize: z = (clamp(x, low, high) - mean) / std; denormalize:
// x = clamp(z std + mean, low, high).
struct Normalizer {
  std::vector<double> mean, std, low, high;

  int dims() const { return int(mean.size()); }
  template <typename T>
  void normalize(const double* x, T* z) const;
  template <typename T>
  void denormalize(const T* z, double* x) const;
};

// Fits a Normalizer to samples (one vector per sample): the clip range is the [lowPercentile,
// highPercentile] percentiles (linear interpolation between order statistics), widened to hold
// every vector of `keep`, so that clipping never erases a value the decoder needs (a stop is
// about one action in 23); mean and population std are those of the clipped samples, the std
// floored at minStd (a dimension constant in the data would divide by zero).
Normalizer fitNormalizer(const std::vector<std::vector<double>>& samples, double lowPercentile,
                         double highPercentile, const std::vector<std::vector<double>>& keep,
                         const std::vector<double>& minStd);

// The floors of the action dimensions' std: a sixth of a primitive's step (0.5 m, 5 deg,
// 0.5 m) and 0.05 for stop.
const std::vector<double>& actionMinStd();
// Every primitive's vector, for fitNormalizer's `keep`.
std::vector<std::vector<double>> primitiveVectors();

// Both normalisers a model carries, and where their statistics came from.
struct Normalization {
  Normalizer action;  // kActionDim dimensions
  Normalizer state;   // kStateDim dimensions (state.h)
  double low_percentile = 1, high_percentile = 99;
  std::string source = "default";  // "default", or what the trainer fitted them to
  Extras extras;                   // unknown fields, kept for the round trip
};

// The documented defaults until training fits them (docs/internals/agent.md): the action
// statistics of the 8 primitives taken once each (the clip range their extremes), and fixed
// state scales from the data set's ranges.
Normalization defaultNormalization();

// JSON text {"action": {dims, mean, std, low, high}, "state": {...}, low_percentile,
// high_percentile, source}; parse errors and wrong sizes name LABEL and the pointer.
std::string normalizationJson(const Normalization& n);
Normalization parseNormalization(const std::string& text, const std::string& label);

}  // namespace fsd::agent::fast
