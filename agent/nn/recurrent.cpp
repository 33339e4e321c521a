#include "agent/nn/recurrent.h"

#include <cmath>
#include <stdexcept>

namespace fsd::nn {

namespace {

template <typename T>
T sigmoid(T z) {
  return T(1) / (T(1) + std::exp(-z));
}

// The gates from the pre-activations z [4H x B], in place: sigmoid for i, f, o, tanh for g.
template <typename T>
void activateGates(Mat<T>& z, int H) {
  z.topRows(2 * H) = z.topRows(2 * H).unaryExpr([](T v) { return sigmoid(v); });
  z.middleRows(2 * H, H) = z.middleRows(2 * H, H).array().tanh().matrix();
  z.bottomRows(H) = z.bottomRows(H).unaryExpr([](T v) { return sigmoid(v); });
}

}  // namespace

template <typename T>
Lstm<T>::Lstm(int input, int hidden) : input_(input), hidden_(hidden) {
  if (input < 1 || hidden < 1) throw std::invalid_argument("Lstm: sizes must be positive");
  weight_ih.resize({4 * hidden, input});
  weight_hh.resize({4 * hidden, hidden});
  bias_ih.resize({4 * hidden});
  bias_hh.resize({4 * hidden});
}

template <typename T>
void Lstm<T>::init(Rng& rng) {
  const double bound = 1.0 / std::sqrt(double(hidden_));
  for (Parameter<T>* p : {&weight_ih, &weight_hh, &bias_ih, &bias_hh})
    fillUniform(p->value, rng, bound);
}

template <typename T>
void Lstm<T>::addParams(const std::string& prefix, ParamList<T>& out) {
  out.push_back({joinName(prefix, "weight_ih"), &weight_ih});
  out.push_back({joinName(prefix, "weight_hh"), &weight_hh});
  out.push_back({joinName(prefix, "bias_ih"), &bias_ih});
  out.push_back({joinName(prefix, "bias_hh"), &bias_hh});
}

template <typename T>
typename Lstm<T>::State Lstm<T>::zeroState(int batch) const {
  return {Mat<T>::Zero(hidden_, batch), Mat<T>::Zero(hidden_, batch)};
}

template <typename T>
std::vector<Mat<T>> Lstm<T>::forward(const std::vector<Mat<T>>& xs, const State& start) {
  const int H = hidden_;
  x_ = xs;
  hPrev_.clear();
  cPrev_.clear();
  gates_.clear();
  tanhC_.clear();
  std::vector<Mat<T>> hs;
  Mat<T> h = start.h, c = start.c;
  for (const Mat<T>& x : xs) {
    if (x.rows() != input_ || x.cols() != h.cols())
      throw std::invalid_argument("Lstm::forward: an input of the wrong shape");
    Mat<T> z(4 * H, x.cols());
    z.noalias() = weight_ih.value * x;
    z.noalias() += weight_hh.value * h;
    z.colwise() += bias_ih.vec() + bias_hh.vec();
    activateGates(z, H);
    hPrev_.push_back(h);
    cPrev_.push_back(c);
    c = (z.middleRows(H, H).array() * c.array() +
         z.topRows(H).array() * z.middleRows(2 * H, H).array())
            .matrix();
    Mat<T> tc = c.array().tanh().matrix();
    h = (z.bottomRows(H).array() * tc.array()).matrix();
    gates_.push_back(std::move(z));
    tanhC_.push_back(std::move(tc));
    hs.push_back(h);
  }
  return hs;
}

template <typename T>
typename Lstm<T>::Grads Lstm<T>::backward(const std::vector<Mat<T>>& dhs, const State& dlast) {
  const int H = hidden_;
  const std::size_t L = gates_.size();
  if (dhs.size() != L) throw std::invalid_argument("Lstm::backward: one gradient per step");
  Grads g;
  g.dxs.resize(L);
  Mat<T> dh = dlast.h, dc = dlast.c;
  for (std::size_t k = L; k-- > 0;) {
    const Mat<T>& z = gates_[k];
    const auto i = z.topRows(H).array(), f = z.middleRows(H, H).array(),
               gg = z.middleRows(2 * H, H).array(), o = z.bottomRows(H).array();
    const auto tc = tanhC_[k].array();
    dh += dhs[k];
    dc.array() += dh.array() * o * (T(1) - tc * tc);
    Mat<T> dz(4 * H, z.cols());
    dz.topRows(H) = (dc.array() * gg * i * (T(1) - i)).matrix();
    dz.middleRows(H, H) = (dc.array() * cPrev_[k].array() * f * (T(1) - f)).matrix();
    dz.middleRows(2 * H, H) = (dc.array() * i * (T(1) - gg * gg)).matrix();
    dz.bottomRows(H) = (dh.array() * tc * o * (T(1) - o)).matrix();
    if (!weight_ih.frozen) weight_ih.grad.noalias() += dz * x_[k].transpose();
    if (!weight_hh.frozen) weight_hh.grad.noalias() += dz * hPrev_[k].transpose();
    if (!bias_ih.frozen) bias_ih.grad.col(0) += dz.rowwise().sum();
    if (!bias_hh.frozen) bias_hh.grad.col(0) += dz.rowwise().sum();
    g.dxs[k].noalias() = weight_ih.value.transpose() * dz;
    dc = (dc.array() * f).matrix();
    dh.noalias() = weight_hh.value.transpose() * dz;
  }
  g.dstart = {dh, dc};
  return g;
}

template <typename T>
void Lstm<T>::step(const ConstRef<T>& x, State& state) const {
  const int H = hidden_;
  Mat<T> z(4 * H, x.cols());
  z.noalias() = weight_ih.value * x;
  z.noalias() += weight_hh.value * state.h;
  z.colwise() += bias_ih.vec() + bias_hh.vec();
  activateGates(z, H);
  state.c = (z.middleRows(H, H).array() * state.c.array() +
             z.topRows(H).array() * z.middleRows(2 * H, H).array())
                .matrix();
  state.h = (z.bottomRows(H).array() * state.c.array().tanh()).matrix();
}

template class Lstm<float>;
template class Lstm<double>;

}  // namespace fsd::nn
