// The shapes every part of the neural core agrees on: activations are column-major
// [features x tokens] matrices (one token = one contiguous column), batches of sequences of
// different lengths are per-sample blocks of columns described by a Layout.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "core/random.h"

namespace fsd::nn {

// Activations, gradients of activations: column-major, a token per column, so that a layer's
// matrix product over all tokens of a batch is one large GEMM.
template <typename T>
using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
// Parameters: row-major so that the bytes are exactly PyTorch's [out, in] tensors.
template <typename T>
using RMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <typename T>
using Vec = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <typename T>
using ConstRef = Eigen::Ref<const Mat<T>>;

// Samples of a batch as consecutive blocks of token columns: sample s owns columns
// [offsets[s], offsets[s+1]).
struct Layout {
  std::vector<int> offsets{0};

  static Layout uniform(int samples, int tokensPerSample) {
    Layout l;
    for (int s = 0; s < samples; ++s) l.offsets.push_back(l.offsets.back() + tokensPerSample);
    return l;
  }
  static Layout fromLengths(const std::vector<int>& lengths) {
    Layout l;
    for (int n : lengths) l.offsets.push_back(l.offsets.back() + n);
    return l;
  }
  int samples() const { return int(offsets.size()) - 1; }
  int tokens() const { return offsets.back(); }
  int begin(int s) const { return offsets[std::size_t(s)]; }
  int length(int s) const { return offsets[std::size_t(s) + 1] - offsets[std::size_t(s)]; }
  bool operator==(const Layout& o) const { return offsets == o.offsets; }
};

// One entry per key token of a batch: 1 = may be attended to, 0 = ignored. Empty = all keys.
using KeyMask = std::vector<std::uint8_t>;

// The seeded generator is the project's one (core/random.h).
using fsd::Rng;

}  // namespace fsd::nn
