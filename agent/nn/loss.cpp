#include "agent/nn/loss.h"

#include <cmath>
#include <stdexcept>

namespace fsd::nn {

template <typename T>
T softmaxCrossEntropy(const Mat<T>& logits, const std::vector<int>& targets, Mat<T>* dlogits) {
  if (Eigen::Index(targets.size()) != logits.cols())
    throw std::runtime_error("cross-entropy: one target per logit column expected");
  int counted = 0;
  for (int t : targets) counted += t >= 0;
  if (dlogits) dlogits->setZero(logits.rows(), logits.cols());
  double loss = 0;
  for (Eigen::Index c = 0; c < logits.cols(); ++c) {
    const int t = targets[std::size_t(c)];
    if (t < 0) continue;
    const T best = logits.col(c).maxCoeff();
    const Vec<T> e = (logits.col(c).array() - best).exp().matrix();
    const T sum = e.sum();
    loss += double(std::log(sum) + best - logits(t, c));
    if (dlogits) {
      dlogits->col(c) = e / (sum * T(counted));
      (*dlogits)(t, c) -= T(1) / T(counted);
    }
  }
  return counted ? T(loss / counted) : T(0);
}

template <typename T>
T mseLoss(const Mat<T>& pred, const Mat<T>& target, Mat<T>* dpred) {
  const Mat<T> diff = pred - target;
  const T n = T(std::max<Eigen::Index>(diff.size(), 1));
  if (dpred) *dpred = diff * (T(2) / n);
  return diff.squaredNorm() / n;
}

template <typename T>
std::vector<int> argmaxColumns(const Mat<T>& m) {
  std::vector<int> out(std::size_t(m.cols()));
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    Eigen::Index r = 0;
    m.col(c).maxCoeff(&r);
    out[std::size_t(c)] = int(r);
  }
  return out;
}

template float softmaxCrossEntropy<float>(const Mat<float>&, const std::vector<int>&, Mat<float>*);
template double softmaxCrossEntropy<double>(const Mat<double>&, const std::vector<int>&,
                                            Mat<double>*);
template float mseLoss<float>(const Mat<float>&, const Mat<float>&, Mat<float>*);
template double mseLoss<double>(const Mat<double>&, const Mat<double>&, Mat<double>*);
template std::vector<int> argmaxColumns<float>(const Mat<float>&);
template std::vector<int> argmaxColumns<double>(const Mat<double>&);

}  // namespace fsd::nn
