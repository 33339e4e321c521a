// Token-wise layers with forward and backward passes: Linear (with optional LoRA adapter),
// LayerNorm, activations, dropout, adaLN modulation and the MLP block. A forward pass caches
// what its backward pass needs; `apply` is the cache-free inference form.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "agent/nn/param.h"

namespace fsd::nn {

// y = W x + b (+ alpha/r * B A x with a LoRA adapter). W is [out, in] as in PyTorch.
template <typename T>
class Linear {
 public:
  Linear() = default;
  Linear(int in, int out, bool bias = true);
  // PyTorch's nn.Linear default: U(-1/sqrt(in), 1/sqrt(in)) for weight and bias.
  void init(Rng& rng);
  Mat<T> forward(const Mat<T>& x);
  Mat<T> backward(const Mat<T>& dy);
  // Inference: y = layer(x) with no cache; y must have out() rows and x's columns.
  void apply(const ConstRef<T>& x, Eigen::Ref<Mat<T>> y) const;
  void addParams(const std::string& prefix, ParamList<T>& out);
  int in() const { return int(weight.shape[1]); }
  int out() const { return int(weight.shape[0]); }
  bool hasBias() const { return hasBias_; }

  // LoRA (Hu et al.): adds lora_A [r, in] (uniform init) and lora_B [out, r] (zeros), so that
  // the adapted layer starts equal to the base; scale = alpha / r. Freezing the base is left to
  // the caller (freezeByPrefix), as PEFT does.
  void enableLora(int rank, double alpha, Rng& rng);
  // Folds the adapter into W (W += scale * B A) and removes it.
  void mergeLora();
  int loraRank() const { return loraRank_; }
  T loraScale() const { return loraScale_; }

  Parameter<T> weight, bias, loraA, loraB;

 private:
  bool hasBias_ = true;
  int loraRank_ = 0;
  T loraScale_ = 0;
  Mat<T> x_, ax_;
};

// The Linear layers of a model under their PyTorch names (`blocks.0.attn.q`): what LoRA wraps.
template <typename T>
using LinearList = std::vector<std::pair<std::string, Linear<T>*>>;

// Normalises each token over its features; with `affine`, y = xhat * weight + bias.
template <typename T>
class LayerNorm {
 public:
  LayerNorm() = default;
  explicit LayerNorm(int dim, bool affine = true, double eps = 1e-5);
  Mat<T> forward(const Mat<T>& x);
  Mat<T> backward(const Mat<T>& dy);
  void apply(const ConstRef<T>& x, Eigen::Ref<Mat<T>> y) const;
  void addParams(const std::string& prefix, ParamList<T>& out);
  bool affine() const { return affine_; }

  Parameter<T> weight, bias;

 private:
  int dim_ = 0;
  bool affine_ = true;
  T eps_ = T(1e-5);
  Mat<T> xhat_;
  Eigen::Matrix<T, 1, Eigen::Dynamic> rstd_;
};

enum class ActivationKind { Gelu, Silu, Relu };  // GELU is the tanh form (PyTorch "tanh")

template <typename T>
class Activation {
 public:
  explicit Activation(ActivationKind kind = ActivationKind::Gelu) : kind_(kind) {}
  Mat<T> forward(const Mat<T>& x);
  Mat<T> backward(const Mat<T>& dy) const;
  void apply(Eigen::Ref<Mat<T>> x) const;  // in place
  ActivationKind kind() const { return kind_; }

 private:
  ActivationKind kind_;
  Mat<T> x_;
};

// Inverted dropout: kept entries are scaled by 1/(1-p) in training, identity otherwise. The
// mask comes from the layer's own seeded stream, so two runs from one seed drop the same units.
template <typename T>
class Dropout {
 public:
  explicit Dropout(double p = 0.0, std::uint64_t seed = 1) : p_(p), rng_(seed) {}
  Mat<T> forward(const Mat<T>& x, bool training);
  Mat<T> backward(const Mat<T>& dy) const;
  void reseed(std::uint64_t seed) { rng_ = Rng(seed); }

 private:
  double p_;
  Rng rng_;
  Mat<T> mask_;  // empty when the last forward was the identity
};

// adaLN modulation per sample s: y = x * (base + scale_s) + shift_s over the tokens of s.
// base = 1 gives DiT's modulate(); base = 0 without shift gives its gate. scale and shift are
// [dim x samples]; an empty shift means none.
template <typename T>
class Modulation {
 public:
  explicit Modulation(T base = 1) : base_(base) {}
  Mat<T> forward(const Mat<T>& x, const ConstRef<T>& scale, const ConstRef<T>& shift,
                 const Layout& layout);
  struct Grads {
    Mat<T> dx, dscale, dshift;
  };
  Grads backward(const Mat<T>& dy) const;

 private:
  T base_;
  Layout layout_;
  Mat<T> x_, scale_;
  bool hasShift_ = false;
};

// fc1 -> activation -> fc2 (timm's Mlp names).
template <typename T>
class Mlp {
 public:
  Mlp() = default;
  Mlp(int dim, int hidden, ActivationKind act = ActivationKind::Gelu);
  void init(Rng& rng);
  Mat<T> forward(const Mat<T>& x);
  Mat<T> backward(const Mat<T>& dy);
  void addParams(const std::string& prefix, ParamList<T>& out);
  void addLinears(const std::string& prefix, LinearList<T>& out);

  Linear<T> fc1, fc2;
  Activation<T> act;
};

}  // namespace fsd::nn
