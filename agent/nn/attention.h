// Multi-head scaled dot-product attention, self or cross, over the per-sample token blocks of
// a batch (tensor.h), with optional key masks. Projections are separate Linears named q, k, v,
// o so that a PyTorch twin maps one to one and LoRA can wrap any of them.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "agent/nn/layers.h"

namespace fsd::nn {

template <typename T>
class MultiHeadAttention {
 public:
  struct Config {
    int dim = 256;       // query width and output width
    int heads = 4;       // dim must be a multiple of heads
    int contextDim = 0;  // width of keys/values' input (cross-attention); 0 = dim
    bool bias = true;
  };
  MultiHeadAttention() = default;
  explicit MultiHeadAttention(const Config& config);
  void init(Rng& rng);

  // Self-attention: every token attends to the tokens of its own sample.
  Mat<T> forward(const Mat<T>& x, const Layout& layout, const KeyMask& mask = {});
  // Cross-attention: the tokens of sample s in x attend to the tokens of sample s in context.
  Mat<T> forward(const Mat<T>& x, const Layout& layout, const Mat<T>& context,
                 const Layout& contextLayout, const KeyMask& contextMask = {});
  // Returns d loss / d x; for cross-attention, d loss / d context is in contextGrad() after.
  Mat<T> backward(const Mat<T>& dy);
  const Mat<T>& contextGrad() const { return dcontext_; }

  void addParams(const std::string& prefix, ParamList<T>& out);
  void addLinears(const std::string& prefix, LinearList<T>& out);
  const Config& config() const { return config_; }

  Linear<T> q, k, v, o;

 private:
  Mat<T> attend(const Layout& lq, const Layout& lk, const KeyMask& mask);
  Config config_;
  bool self_ = true;
  Layout lq_, lk_;
  Mat<T> Q_, K_, V_;
  std::vector<Mat<T>> probs_;  // per (sample, head): [keys x queries]
  Mat<T> dcontext_;
};

// Softmax of each column of `scores` in place, with masked rows (mask[keyOffset + row] == 0)
// excluded; a column with every key masked becomes zeros. Shared by training and inference.
template <typename T, typename Derived>
void maskedColumnSoftmax(Eigen::MatrixBase<Derived>& scores, const KeyMask& mask, int keyOffset) {
  for (Eigen::Index c = 0; c < scores.cols(); ++c) {
    T best = -std::numeric_limits<T>::infinity();
    for (Eigen::Index r = 0; r < scores.rows(); ++r)
      if (mask.empty() || mask[std::size_t(keyOffset + r)]) best = std::max(best, scores(r, c));
    if (best == -std::numeric_limits<T>::infinity()) {
      scores.col(c).setZero();
      continue;
    }
    T sum = 0;
    for (Eigen::Index r = 0; r < scores.rows(); ++r) {
      const T e =
          (mask.empty() || mask[std::size_t(keyOffset + r)]) ? std::exp(scores(r, c) - best) : T(0);
      scores(r, c) = e;
      sum += e;
    }
    scores.col(c) /= sum;
  }
}

}  // namespace fsd::nn
