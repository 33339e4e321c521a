#include "agent/nn/embedding.h"

#include <cmath>
#include <stdexcept>

namespace fsd::nn {

template <typename T>
TokenEmbedding<T>::TokenEmbedding(int vocab, int dim) {
  weight.resize({vocab, dim});
}

template <typename T>
void TokenEmbedding<T>::init(Rng& rng, double stddev) {
  for (Eigen::Index i = 0; i < weight.value.size(); ++i)
    weight.value.data()[i] = T(stddev * rng.normalPaired());
}

template <typename T>
Mat<T> TokenEmbedding<T>::forward(const std::vector<int>& ids) {
  ids_ = ids;
  const Eigen::Index vocab = weight.value.rows();
  Mat<T> y(weight.value.cols(), Eigen::Index(ids.size()));
  for (std::size_t j = 0; j < ids.size(); ++j) {
    if (ids[j] < 0 || ids[j] >= vocab)
      throw std::runtime_error("token id " + std::to_string(ids[j]) +
                               " outside the vocabulary of " + std::to_string(vocab));
    y.col(Eigen::Index(j)) = weight.value.row(ids[j]).transpose();
  }
  return y;
}

template <typename T>
void TokenEmbedding<T>::backward(const Mat<T>& dy) {
  if (weight.frozen) return;
  for (std::size_t j = 0; j < ids_.size(); ++j)
    weight.grad.row(ids_[j]) += dy.col(Eigen::Index(j)).transpose();
}

template <typename T>
void TokenEmbedding<T>::addParams(const std::string& prefix, ParamList<T>& out) {
  out.push_back({joinName(prefix, "weight"), &weight});
}

template <typename T>
PositionEmbedding<T>::PositionEmbedding(int maxLength, int dim) {
  weight.resize({maxLength, dim});
}

template <typename T>
void PositionEmbedding<T>::init(Rng& rng, double stddev) {
  for (Eigen::Index i = 0; i < weight.value.size(); ++i)
    weight.value.data()[i] = T(stddev * rng.normalPaired());
}

template <typename T>
Mat<T> PositionEmbedding<T>::forward(const Mat<T>& x, const Layout& layout) {
  layout_ = layout;
  Mat<T> y = x;
  for (int s = 0; s < layout.samples(); ++s) {
    if (layout.length(s) > weight.value.rows())
      throw std::runtime_error("sequence of " + std::to_string(layout.length(s)) +
                               " tokens is longer than the position table (" +
                               std::to_string(weight.value.rows()) + ")");
    for (int j = 0; j < layout.length(s); ++j)
      y.col(layout.begin(s) + j) += weight.value.row(j).transpose();
  }
  return y;
}

template <typename T>
Mat<T> PositionEmbedding<T>::backward(const Mat<T>& dy) {
  if (!weight.frozen)
    for (int s = 0; s < layout_.samples(); ++s)
      for (int j = 0; j < layout_.length(s); ++j)
        weight.grad.row(j) += dy.col(layout_.begin(s) + j).transpose();
  return dy;
}

template <typename T>
void PositionEmbedding<T>::addParams(const std::string& prefix, ParamList<T>& out) {
  out.push_back({joinName(prefix, "weight"), &weight});
}

template <typename T>
Mat<T> sinusoidalEmbedding(const std::vector<T>& t, int dim, double maxPeriod) {
  if (dim % 2) throw std::runtime_error("sinusoidal embedding needs an even dimension");
  const int half = dim / 2;
  Mat<T> y(dim, Eigen::Index(t.size()));
  for (std::size_t s = 0; s < t.size(); ++s)
    for (int i = 0; i < half; ++i) {
      const double f = std::exp(-std::log(maxPeriod) * i / half);
      y(i, Eigen::Index(s)) = T(std::cos(double(t[s]) * f));
      y(half + i, Eigen::Index(s)) = T(std::sin(double(t[s]) * f));
    }
  return y;
}

template <typename T>
std::vector<T> sinusoidalEmbeddingBackward(const std::vector<T>& t, const Mat<T>& dy,
                                           double maxPeriod) {
  const int half = int(dy.rows()) / 2;
  std::vector<T> dt(t.size(), T(0));
  for (std::size_t s = 0; s < t.size(); ++s)
    for (int i = 0; i < half; ++i) {
      const double f = std::exp(-std::log(maxPeriod) * i / half);
      dt[s] += T(-std::sin(double(t[s]) * f) * f) * dy(i, Eigen::Index(s)) +
               T(std::cos(double(t[s]) * f) * f) * dy(half + i, Eigen::Index(s));
    }
  return dt;
}

template <typename T>
PatchEmbedding<T>::PatchEmbedding(const Config& config) : config_(config) {
  if (config.patch <= 0 || config.height % config.patch || config.width % config.patch)
    throw std::runtime_error("patch embedding: image size must be a multiple of the patch size");
  weight.resize({config.dim, config.channels, config.patch, config.patch});
  bias.resize({config.dim});
}

template <typename T>
void PatchEmbedding<T>::init(Rng& rng) {
  const double bound = 1.0 / std::sqrt(double(weight.value.cols()));
  for (Eigen::Index i = 0; i < weight.value.size(); ++i)
    weight.value.data()[i] = T(rng.uniform(-bound, bound));
  for (Eigen::Index i = 0; i < bias.value.size(); ++i)
    bias.value.data()[i] = T(rng.uniform(-bound, bound));
}

template <typename T>
Mat<T> PatchEmbedding<T>::im2col(const Mat<T>& images) const {
  const int c = config_.channels, h = config_.height, w = config_.width, p = config_.patch;
  const int np = patchesPerImage(), pw = w / p;
  Mat<T> cols(c * p * p, images.cols() * np);
  for (Eigen::Index s = 0; s < images.cols(); ++s)
    for (int k = 0; k < np; ++k) {
      const int py = (k / pw) * p, px = (k % pw) * p;
      auto col = cols.col(s * np + k);
      int r = 0;
      for (int ch = 0; ch < c; ++ch)
        for (int y = 0; y < p; ++y)
          for (int x = 0; x < p; ++x)
            col(r++) = images(Eigen::Index(ch) * h * w + (py + y) * w + px + x, s);
    }
  return cols;
}

template <typename T>
Mat<T> PatchEmbedding<T>::forward(const Mat<T>& images) {
  if (images.rows() != Eigen::Index(config_.channels) * config_.height * config_.width)
    throw std::runtime_error("patch embedding: image column has the wrong size");
  samples_ = int(images.cols());
  cols_ = im2col(images);
  Mat<T> y(config_.dim, cols_.cols());
  y.noalias() = weight.value * cols_;
  y.colwise() += bias.vec();
  return y;
}

template <typename T>
Mat<T> PatchEmbedding<T>::backward(const Mat<T>& dy) {
  if (!weight.frozen) weight.grad.noalias() += dy * cols_.transpose();
  if (!bias.frozen) bias.grad.col(0) += dy.rowwise().sum();
  const Mat<T> dcols = weight.value.transpose() * dy;
  const int c = config_.channels, h = config_.height, w = config_.width, p = config_.patch;
  const int np = patchesPerImage(), pw = w / p;
  Mat<T> dimg = Mat<T>::Zero(Eigen::Index(c) * h * w, samples_);
  for (int s = 0; s < samples_; ++s)
    for (int k = 0; k < np; ++k) {
      const int py = (k / pw) * p, px = (k % pw) * p;
      const auto col = dcols.col(Eigen::Index(s) * np + k);
      int r = 0;
      for (int ch = 0; ch < c; ++ch)
        for (int y = 0; y < p; ++y)
          for (int x = 0; x < p; ++x)
            dimg(Eigen::Index(ch) * h * w + (py + y) * w + px + x, s) += col(r++);
    }
  return dimg;
}

template <typename T>
void PatchEmbedding<T>::addParams(const std::string& prefix, ParamList<T>& out) {
  out.push_back({joinName(prefix, "weight"), &weight});
  out.push_back({joinName(prefix, "bias"), &bias});
}

#define FSD_NN_INSTANTIATE(T)                                                                  \
  template class TokenEmbedding<T>;                                                            \
  template class PositionEmbedding<T>;                                                         \
  template class PatchEmbedding<T>;                                                            \
  template Mat<T> sinusoidalEmbedding<T>(const std::vector<T>&, int, double);                  \
  template std::vector<T> sinusoidalEmbeddingBackward<T>(const std::vector<T>&, const Mat<T>&, \
                                                         double);
FSD_NN_INSTANTIATE(float)
FSD_NN_INSTANTIATE(double)

}  // namespace fsd::nn
