#include "agent/nn/optim.h"

#include <algorithm>
#include <cmath>

namespace fsd::nn {

template <typename T>
AdamW<T>::AdamW(ParamList<T> params, const Config& config)
    : params_(std::move(params)), config_(config) {
  for (const auto& p : params_) {
    m_.push_back(RMat<T>::Zero(p.param->value.rows(), p.param->value.cols()));
    v_.push_back(RMat<T>::Zero(p.param->value.rows(), p.param->value.cols()));
  }
}

template <typename T>
void AdamW<T>::step(double lr) {
  if (lr < 0) lr = config_.lr;
  ++t_;
  const double c1 = 1 - std::pow(config_.beta1, t_), c2 = 1 - std::pow(config_.beta2, t_);
  const T b1 = T(config_.beta1), b2 = T(config_.beta2);
  const T stepSize = T(lr / c1), invSqrtC2 = T(1 / std::sqrt(c2)), eps = T(config_.eps);
  const T decay = T(1 - lr * config_.weightDecay);
  for (std::size_t i = 0; i < params_.size(); ++i) {
    Parameter<T>& p = *params_[i].param;
    if (p.frozen) continue;
    m_[i] = b1 * m_[i] + (T(1) - b1) * p.grad;
    v_[i] = b2 * v_[i] + (T(1) - b2) * p.grad.cwiseAbs2();
    p.value *= decay;
    p.value.array() -= stepSize * m_[i].array() / (v_[i].array().sqrt() * invSqrtC2 + eps);
  }
}

template <typename T>
double clipGradNorm(const ParamList<T>& params, double maxNorm) {
  double sq = 0;
  for (const auto& p : params)
    if (!p.param->frozen) sq += double(p.param->grad.squaredNorm());
  const double norm = std::sqrt(sq);
  if (norm > maxNorm && norm > 0) {
    const T s = T(maxNorm / norm);
    for (const auto& p : params)
      if (!p.param->frozen) p.param->grad *= s;
  }
  return norm;
}

double warmupCosineLr(int step, int warmup, int total, double peak, double minLr) {
  if (warmup > 0 && step < warmup) return peak * double(step + 1) / warmup;
  if (step >= total) return minLr;
  const double progress = double(step - warmup) / std::max(1, total - warmup);
  return minLr + 0.5 * (peak - minLr) * (1 + std::cos(3.14159265358979323846 * progress));
}

template class AdamW<float>;
template class AdamW<double>;
template double clipGradNorm<float>(const ParamList<float>&, double);
template double clipGradNorm<double>(const ParamList<double>&, double);

}  // namespace fsd::nn
