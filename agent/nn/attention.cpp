#include "agent/nn/attention.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace fsd::nn {

template <typename T>
MultiHeadAttention<T>::MultiHeadAttention(const Config& config) : config_(config) {
  if (config.heads <= 0 || config.dim % config.heads)
    throw std::runtime_error("attention: dim must be a multiple of heads");
  const int cd = config.contextDim > 0 ? config.contextDim : config.dim;
  q = Linear<T>(config.dim, config.dim, config.bias);
  k = Linear<T>(cd, config.dim, config.bias);
  v = Linear<T>(cd, config.dim, config.bias);
  o = Linear<T>(config.dim, config.dim, config.bias);
}

template <typename T>
void MultiHeadAttention<T>::init(Rng& rng) {
  q.init(rng);
  k.init(rng);
  v.init(rng);
  o.init(rng);
}

template <typename T>
Mat<T> MultiHeadAttention<T>::forward(const Mat<T>& x, const Layout& layout, const KeyMask& mask) {
  self_ = true;
  Q_ = q.forward(x);
  K_ = k.forward(x);
  V_ = v.forward(x);
  return o.forward(attend(layout, layout, mask));
}

template <typename T>
Mat<T> MultiHeadAttention<T>::forward(const Mat<T>& x, const Layout& layout, const Mat<T>& context,
                                      const Layout& contextLayout, const KeyMask& contextMask) {
  self_ = false;
  Q_ = q.forward(x);
  K_ = k.forward(context);
  V_ = v.forward(context);
  return o.forward(attend(layout, contextLayout, contextMask));
}

template <typename T>
Mat<T> MultiHeadAttention<T>::attend(const Layout& lq, const Layout& lk, const KeyMask& mask) {
  if (lq.samples() != lk.samples() || lq.tokens() != Q_.cols() || lk.tokens() != K_.cols())
    throw std::runtime_error("attention: layouts do not match the tokens");
  if (!mask.empty() && int(mask.size()) != lk.tokens())
    throw std::runtime_error("attention: key mask size differs from the number of keys");
  lq_ = lq;
  lk_ = lk;
  const int heads = config_.heads, dh = config_.dim / heads;
  const T scale = T(1) / std::sqrt(T(dh));
  probs_.resize(std::size_t(lq.samples()) * heads);
  Mat<T> out(config_.dim, Q_.cols());
  for (int s = 0; s < lq.samples(); ++s)
    for (int h = 0; h < heads; ++h) {
      const auto Qh = Q_.block(h * dh, lq.begin(s), dh, lq.length(s));
      const auto Kh = K_.block(h * dh, lk.begin(s), dh, lk.length(s));
      const auto Vh = V_.block(h * dh, lk.begin(s), dh, lk.length(s));
      Mat<T>& P = probs_[std::size_t(s) * heads + h];
      P.noalias() = scale * (Kh.transpose() * Qh);
      maskedColumnSoftmax<T>(P, mask, lk.begin(s));
      out.block(h * dh, lq.begin(s), dh, lq.length(s)).noalias() = Vh * P;
    }
  return out;
}

template <typename T>
Mat<T> MultiHeadAttention<T>::backward(const Mat<T>& dy) {
  const Mat<T> dO = o.backward(dy);
  const int heads = config_.heads, dh = config_.dim / heads;
  const T scale = T(1) / std::sqrt(T(dh));
  Mat<T> dQ(Q_.rows(), Q_.cols()), dK = Mat<T>::Zero(K_.rows(), K_.cols()),
                                   dV = Mat<T>::Zero(V_.rows(), V_.cols());
  for (int s = 0; s < lq_.samples(); ++s)
    for (int h = 0; h < heads; ++h) {
      const Mat<T>& P = probs_[std::size_t(s) * heads + h];
      const auto Qh = Q_.block(h * dh, lq_.begin(s), dh, lq_.length(s));
      const auto Kh = K_.block(h * dh, lk_.begin(s), dh, lk_.length(s));
      const auto Vh = V_.block(h * dh, lk_.begin(s), dh, lk_.length(s));
      const auto dOh = dO.block(h * dh, lq_.begin(s), dh, lq_.length(s));
      dV.block(h * dh, lk_.begin(s), dh, lk_.length(s)).noalias() += dOh * P.transpose();
      Mat<T> dS = Vh.transpose() * dOh;  // d loss / d P, then through the softmax
      const auto colDot = (dS.array() * P.array()).colwise().sum().eval();
      dS = (P.array() * (dS.array().rowwise() - colDot)).matrix() * scale;
      dQ.block(h * dh, lq_.begin(s), dh, lq_.length(s)).noalias() = Kh * dS;
      dK.block(h * dh, lk_.begin(s), dh, lk_.length(s)).noalias() += Qh * dS.transpose();
    }
  Mat<T> dx = q.backward(dQ);
  Mat<T> dctx = k.backward(dK);
  dctx += v.backward(dV);
  if (self_) {
    dx += dctx;
    dcontext_.resize(0, 0);
  } else {
    dcontext_ = std::move(dctx);
  }
  return dx;
}

template <typename T>
void MultiHeadAttention<T>::addParams(const std::string& prefix, ParamList<T>& out) {
  q.addParams(joinName(prefix, "q"), out);
  k.addParams(joinName(prefix, "k"), out);
  v.addParams(joinName(prefix, "v"), out);
  o.addParams(joinName(prefix, "o"), out);
}

template <typename T>
void MultiHeadAttention<T>::addLinears(const std::string& prefix, LinearList<T>& out) {
  out.push_back({joinName(prefix, "q"), &q});
  out.push_back({joinName(prefix, "k"), &k});
  out.push_back({joinName(prefix, "v"), &v});
  out.push_back({joinName(prefix, "o"), &o});
}

template class MultiHeadAttention<float>;
template class MultiHeadAttention<double>;

}  // namespace fsd::nn
