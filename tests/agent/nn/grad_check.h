// Finite-difference gradient checks in double precision: the loss is sum(R * y) for a fixed
// random R, so that the backward pass is fed dy = R; every entry of every checked tensor is
// compared with a central difference (step 1e-6, error ~1e-9 relative), tolerance 1e-6.
#pragma once

#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <string>

#include "agent/nn/param.h"

namespace fsd::nn::test {

using M = Mat<double>;

inline M randomMat(Rng& rng, Eigen::Index rows, Eigen::Index cols, double scale = 1.0) {
  M m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = scale * rng.uniform(-1, 1);
  return m;
}

inline void randomize(const ParamList<double>& params, Rng& rng, double scale = 0.5) {
  for (const auto& p : params)
    for (Eigen::Index i = 0; i < p.param->value.size(); ++i)
      p.param->value.data()[i] = scale * rng.uniform(-1, 1);
}

// Every parameter has a non-zero gradient but the attention keys' biases: adding q . b_k to
// all scores of a query leaves its softmax as it is, so theirs is 0.
inline void requireEveryGradientButKeyBiases(const ParamList<double>& params) {
  for (const auto& p : params) {
    INFO(p.name);
    const bool keyBias = p.name.size() > 7 && p.name.compare(p.name.size() - 7, 7, ".k.bias") == 0;
    REQUIRE(p.param->grad.isZero() == keyBias);
  }
}

class GradCheck {
 public:
  GradCheck(std::function<M()> forward, std::function<void(const M&)> backward,
            ParamList<double> params = {})
      : forward_(std::move(forward)), backward_(std::move(backward)), params_(std::move(params)) {}

  // Forward and backward once, with zeroed parameter gradients: the analytic gradients.
  void run() {
    zeroGrad(params_);
    const M y = forward_();
    Rng rng(777);
    weights_ = randomMat(rng, y.rows(), y.cols());
    backward_(weights_);
  }

  double loss() { return (forward_().array() * weights_.array()).sum(); }

  void check(const std::string& name, double* x, const double* grad, Eigen::Index n) {
    const double eps = 1e-6;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double saved = x[i];
      x[i] = saved + eps;
      const double up = loss();
      x[i] = saved - eps;
      const double down = loss();
      x[i] = saved;
      const double numeric = (up - down) / (2 * eps);
      INFO(name << "[" << i << "]: analytic " << grad[i] << ", numeric " << numeric);
      REQUIRE(std::abs(grad[i] - numeric) <= 1e-6 * std::max(1.0, std::abs(numeric)));
    }
  }
  template <typename A, typename B>
  void check(const std::string& name, A& x, const B& grad) {
    REQUIRE(x.size() == grad.size());
    check(name, x.data(), grad.data(), x.size());
  }
  void checkParams() {
    for (const auto& p : params_) {
      if (p.param->frozen) continue;
      const RMat<double> g = p.param->grad;  // loss() re-runs forward only; grads stay put
      check(p.name, p.param->value.data(), g.data(), p.param->value.size());
    }
  }

 private:
  std::function<M()> forward_;
  std::function<void(const M&)> backward_;
  ParamList<double> params_;
  M weights_;
};

}  // namespace fsd::nn::test
