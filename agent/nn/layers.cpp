#include "agent/nn/layers.h"

#include <cmath>
#include <stdexcept>

namespace fsd::nn {

// ---------------------------------------------------------------- Linear

template <typename T>
Linear<T>::Linear(int in, int out, bool bias) : hasBias_(bias) {
  weight.resize({out, in});
  if (bias) this->bias.resize({out});
}

template <typename T>
void Linear<T>::init(Rng& rng) {
  const double bound = 1.0 / std::sqrt(double(in()));
  fillUniform(weight.value, rng, bound);
  if (hasBias_) fillUniform(bias.value, rng, bound);
}

template <typename T>
Mat<T> Linear<T>::forward(const Mat<T>& x) {
  x_ = x;
  Mat<T> y(out(), x.cols());
  y.noalias() = weight.value * x;
  if (hasBias_) y.colwise() += bias.vec();
  if (loraRank_ > 0) {
    ax_.noalias() = loraA.value * x;
    y.noalias() += loraScale_ * (loraB.value * ax_);
  }
  return y;
}

template <typename T>
Mat<T> Linear<T>::backward(const Mat<T>& dy) {
  // Frozen parameters get no gradient: skipping dW is what makes LoRA training cheap.
  if (!weight.frozen) weight.grad.noalias() += dy * x_.transpose();
  if (hasBias_ && !bias.frozen) bias.grad.col(0) += dy.rowwise().sum();
  Mat<T> dx(in(), dy.cols());
  dx.noalias() = weight.value.transpose() * dy;
  if (loraRank_ > 0) {
    if (!loraB.frozen) loraB.grad.noalias() += loraScale_ * (dy * ax_.transpose());
    Mat<T> dax = loraScale_ * (loraB.value.transpose() * dy);
    if (!loraA.frozen) loraA.grad.noalias() += dax * x_.transpose();
    dx.noalias() += loraA.value.transpose() * dax;
  }
  return dx;
}

template <typename T>
void Linear<T>::apply(const ConstRef<T>& x, Eigen::Ref<Mat<T>> y) const {
  y.noalias() = weight.value * x;
  if (hasBias_) y.colwise() += bias.vec();
  if (loraRank_ > 0) y.noalias() += loraScale_ * (loraB.value * (loraA.value * x));
}

template <typename T>
void Linear<T>::addParams(const std::string& prefix, ParamList<T>& out) {
  out.push_back({joinName(prefix, "weight"), &weight});
  if (hasBias_) out.push_back({joinName(prefix, "bias"), &bias});
  if (loraRank_ > 0) {
    out.push_back({joinName(prefix, "lora_A.weight"), &loraA});
    out.push_back({joinName(prefix, "lora_B.weight"), &loraB});
  }
}

template <typename T>
void Linear<T>::enableLora(int rank, double alpha, Rng& rng) {
  if (rank <= 0) throw std::runtime_error("LoRA rank must be positive");
  loraRank_ = rank;
  loraScale_ = T(alpha / rank);
  loraA.resize({rank, in()});
  loraB.resize({out(), rank});
  fillUniform(loraA.value, rng, 1.0 / std::sqrt(double(in())));
}

template <typename T>
void Linear<T>::mergeLora() {
  if (loraRank_ == 0) return;
  weight.value.noalias() += loraScale_ * (loraB.value * loraA.value);
  loraRank_ = 0;
  loraA = Parameter<T>();
  loraB = Parameter<T>();
  ax_.resize(0, 0);
}

// ---------------------------------------------------------------- LayerNorm

template <typename T>
LayerNorm<T>::LayerNorm(int dim, bool affine, double eps)
    : dim_(dim), affine_(affine), eps_(T(eps)) {
  if (affine) {
    weight.resize({dim});
    weight.value.setOnes();
    bias.resize({dim});
  }
}

template <typename T>
Mat<T> LayerNorm<T>::forward(const Mat<T>& x) {
  const auto mean = x.colwise().mean();
  Mat<T> xc = x.rowwise() - mean;
  rstd_ = ((xc.array().square().colwise().sum() / T(dim_)) + eps_).rsqrt().matrix();
  xhat_ = xc.array().rowwise() * rstd_.array();
  if (!affine_) return xhat_;
  Mat<T> y = (xhat_.array().colwise() * weight.vec().array()).matrix();
  y.colwise() += bias.vec();
  return y;
}

template <typename T>
Mat<T> LayerNorm<T>::backward(const Mat<T>& dy) {
  Mat<T> dxhat;
  if (affine_) {
    if (!weight.frozen) weight.grad.col(0) += (dy.array() * xhat_.array()).rowwise().sum().matrix();
    if (!bias.frozen) bias.grad.col(0) += dy.rowwise().sum();
    dxhat = dy.array().colwise() * weight.vec().array();
  } else {
    dxhat = dy;
  }
  const auto m1 = (dxhat.colwise().sum() / T(dim_)).eval();
  const auto m2 = ((dxhat.array() * xhat_.array()).colwise().sum() / T(dim_)).eval();
  Mat<T> dx = (dxhat.rowwise() - m1).array() - xhat_.array().rowwise() * m2.array();
  dx.array().rowwise() *= rstd_.array();
  return dx;
}

template <typename T>
void LayerNorm<T>::apply(const ConstRef<T>& x, Eigen::Ref<Mat<T>> y) const {
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    const T mean = x.col(c).mean();
    y.col(c) = x.col(c).array() - mean;
    const T r = T(1) / std::sqrt(y.col(c).squaredNorm() / T(dim_) + eps_);
    if (affine_)
      y.col(c) = (y.col(c).array() * r * weight.vec().array() + bias.vec().array()).matrix();
    else
      y.col(c) *= r;
  }
}

template <typename T>
void LayerNorm<T>::addParams(const std::string& prefix, ParamList<T>& out) {
  if (!affine_) return;
  out.push_back({joinName(prefix, "weight"), &weight});
  out.push_back({joinName(prefix, "bias"), &bias});
}

// ---------------------------------------------------------------- activations

namespace {
constexpr double kGeluC = 0.7978845608028654;  // sqrt(2 / pi)
constexpr double kGeluA = 0.044715;
}  // namespace

template <typename T>
void Activation<T>::apply(Eigen::Ref<Mat<T>> x) const {
  auto a = x.array();
  switch (kind_) {
    case ActivationKind::Gelu:
      a = T(0.5) * a * (T(1) + (T(kGeluC) * (a + T(kGeluA) * a.cube())).tanh());
      break;
    case ActivationKind::Silu: a = a / (T(1) + (-a).exp()); break;
    case ActivationKind::Relu: a = a.max(T(0)); break;
  }
}

template <typename T>
Mat<T> Activation<T>::forward(const Mat<T>& x) {
  x_ = x;
  Mat<T> y = x;
  apply(y);
  return y;
}

template <typename T>
Mat<T> Activation<T>::backward(const Mat<T>& dy) const {
  const auto x = x_.array();
  Mat<T> d(x_.rows(), x_.cols());
  switch (kind_) {
    case ActivationKind::Gelu: {
      const auto t = (T(kGeluC) * (x + T(kGeluA) * x.cube())).tanh().eval();
      d.array() = T(0.5) * (T(1) + t) + T(0.5) * x * (T(1) - t.square()) * T(kGeluC) *
                                            (T(1) + T(3 * kGeluA) * x.square());
      break;
    }
    case ActivationKind::Silu: {
      const auto s = (T(1) / (T(1) + (-x).exp())).eval();
      d.array() = s * (T(1) + x * (T(1) - s));
      break;
    }
    case ActivationKind::Relu: d.array() = (x > T(0)).template cast<T>(); break;
  }
  return (d.array() * dy.array()).matrix();
}

// ---------------------------------------------------------------- Dropout

template <typename T>
Mat<T> Dropout<T>::forward(const Mat<T>& x, bool training) {
  if (!training || p_ <= 0) {
    mask_.resize(0, 0);
    return x;
  }
  mask_.resize(x.rows(), x.cols());
  const T keep = T(1.0 / (1.0 - p_));
  for (Eigen::Index i = 0; i < mask_.size(); ++i)
    mask_.data()[i] = rng_.uniform() < p_ ? T(0) : keep;
  return (x.array() * mask_.array()).matrix();
}

template <typename T>
Mat<T> Dropout<T>::backward(const Mat<T>& dy) const {
  if (mask_.size() == 0) return dy;
  return (dy.array() * mask_.array()).matrix();
}

// ---------------------------------------------------------------- Modulation

template <typename T>
Mat<T> Modulation<T>::forward(const Mat<T>& x, const ConstRef<T>& scale, const ConstRef<T>& shift,
                              const Layout& layout) {
  if (layout.tokens() != x.cols() || scale.cols() != layout.samples())
    throw std::runtime_error("Modulation: layout does not match the tokens or the scales");
  layout_ = layout;
  x_ = x;
  scale_ = scale;
  hasShift_ = shift.size() > 0;
  Mat<T> y(x.rows(), x.cols());
  for (int s = 0; s < layout.samples(); ++s) {
    auto ys = y.middleCols(layout.begin(s), layout.length(s));
    ys = x.middleCols(layout.begin(s), layout.length(s)).array().colwise() *
         (scale.col(s).array() + base_);
    if (hasShift_) ys.colwise() += shift.col(s);
  }
  return y;
}

template <typename T>
typename Modulation<T>::Grads Modulation<T>::backward(const Mat<T>& dy) const {
  Grads g;
  g.dx.resize(x_.rows(), x_.cols());
  g.dscale.resize(scale_.rows(), scale_.cols());
  if (hasShift_) g.dshift.resize(scale_.rows(), scale_.cols());
  for (int s = 0; s < layout_.samples(); ++s) {
    const auto dys = dy.middleCols(layout_.begin(s), layout_.length(s));
    const auto xs = x_.middleCols(layout_.begin(s), layout_.length(s));
    g.dx.middleCols(layout_.begin(s), layout_.length(s)) =
        dys.array().colwise() * (scale_.col(s).array() + base_);
    g.dscale.col(s) = (dys.array() * xs.array()).rowwise().sum().matrix();
    if (hasShift_) g.dshift.col(s) = dys.rowwise().sum();
  }
  return g;
}

// ---------------------------------------------------------------- Mlp

template <typename T>
Mlp<T>::Mlp(int dim, int hidden, ActivationKind kind)
    : fc1(dim, hidden), fc2(hidden, dim), act(kind) {}

template <typename T>
void Mlp<T>::init(Rng& rng) {
  fc1.init(rng);
  fc2.init(rng);
}

template <typename T>
Mat<T> Mlp<T>::forward(const Mat<T>& x) {
  return fc2.forward(act.forward(fc1.forward(x)));
}

template <typename T>
Mat<T> Mlp<T>::backward(const Mat<T>& dy) {
  return fc1.backward(act.backward(fc2.backward(dy)));
}

template <typename T>
void Mlp<T>::addParams(const std::string& prefix, ParamList<T>& out) {
  fc1.addParams(joinName(prefix, "fc1"), out);
  fc2.addParams(joinName(prefix, "fc2"), out);
}

template <typename T>
void Mlp<T>::addLinears(const std::string& prefix, LinearList<T>& out) {
  out.push_back({joinName(prefix, "fc1"), &fc1});
  out.push_back({joinName(prefix, "fc2"), &fc2});
}

#define FSD_NN_INSTANTIATE(T)   \
  template class Linear<T>;     \
  template class LayerNorm<T>;  \
  template class Activation<T>; \
  template class Dropout<T>;    \
  template class Modulation<T>; \
  template class Mlp<T>;
FSD_NN_INSTANTIATE(float)
FSD_NN_INSTANTIATE(double)

}  // namespace fsd::nn
