// Training machinery over a ParamList: AdamW with decoupled weight decay (DESIGN.md: 1e-5),
// gradient-norm clipping and the warm-up + cosine learning-rate schedule.
#pragma once

#include <vector>

#include "agent/nn/param.h"

namespace fsd::nn {

template <typename T>
class AdamW {
 public:
  struct Config {
    double lr = 1e-3;
    double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
    double weightDecay = 1e-5;  // decoupled (Loshchilov & Hutter): p -= lr * wd * p
  };
  AdamW(ParamList<T> params, const Config& config);
  // One update of every unfrozen parameter from its accumulated gradient; lr < 0 = config.lr.
  void step(double lr = -1);
  int steps() const { return t_; }
  const ParamList<T>& params() const { return params_; }

  // The moment estimates, one per parameter in list order, and the step count: what a
  // checkpoint saves so that a resumed run continues bit for bit.
  std::vector<RMat<T>>& firstMoments() { return m_; }
  std::vector<RMat<T>>& secondMoments() { return v_; }
  const std::vector<RMat<T>>& firstMoments() const { return m_; }
  const std::vector<RMat<T>>& secondMoments() const { return v_; }
  void setSteps(int t) { t_ = t; }

 private:
  ParamList<T> params_;
  Config config_;
  std::vector<RMat<T>> m_, v_;
  int t_ = 0;
};

// Scales all unfrozen gradients so that their global L2 norm is at most maxNorm; returns the
// norm before clipping.
template <typename T>
double clipGradNorm(const ParamList<T>& params, double maxNorm);

// Linear warm-up from 0 to peak over `warmup` steps, then cosine decay to minLr at `total`.
double warmupCosineLr(int step, int warmup, int total, double peak, double minLr = 0);

}  // namespace fsd::nn
