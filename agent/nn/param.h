// Named trainable tensors: each layer owns its Parameters and lists them under PyTorch-style
// names (`blocks.3.attn.q.weight`), so that freezing, counting, optimisers and model files all
// work on one flat ParamList.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "agent/nn/tensor.h"

namespace fsd::nn {

template <typename T>
struct Parameter {
  std::vector<std::int64_t> shape;  // PyTorch's shape, e.g. [out, in]
  RMat<T> value;                    // shape[0] x (product of the rest); [n x 1] for a vector
  RMat<T> grad;                     // same size; accumulated by backward passes
  bool frozen =
      false;  // frozen: no gradient accumulated, no optimiser step (inputs still get theirs)

  void resize(std::vector<std::int64_t> newShape) {
    shape = std::move(newShape);
    std::int64_t rest = 1;
    for (std::size_t i = 1; i < shape.size(); ++i) rest *= shape[i];
    const std::int64_t rows = shape.empty() ? 1 : shape[0];
    value = RMat<T>::Zero(rows, rest);
    grad = RMat<T>::Zero(rows, rest);
  }
  std::int64_t size() const { return value.size(); }
  // A 1-D parameter (bias, norm weight) as a column vector.
  auto vec() { return value.col(0); }
  auto vec() const { return value.col(0); }
};

// Every entry U(-bound, bound), in storage order: PyTorch's default initialisers.
template <typename T>
void fillUniform(RMat<T>& m, Rng& rng, double bound) {
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = T(rng.uniform(-bound, bound));
}

template <typename T>
struct NamedParam {
  std::string name;
  Parameter<T>* param = nullptr;
};
template <typename T>
using ParamList = std::vector<NamedParam<T>>;

inline std::string joinName(const std::string& prefix, const std::string& name) {
  return prefix.empty() ? name : prefix + "." + name;
}

template <typename T>
std::int64_t countParams(const ParamList<T>& list, bool trainableOnly = false) {
  std::int64_t n = 0;
  for (const auto& p : list)
    if (!trainableOnly || !p.param->frozen) n += p.param->size();
  return n;
}

// Freezes (or unfreezes) every parameter whose name starts with `prefix` ("" = all); returns
// how many matched.
template <typename T>
int freezeByPrefix(const ParamList<T>& list, const std::string& prefix, bool frozen = true) {
  int n = 0;
  for (const auto& p : list)
    if (p.name.compare(0, prefix.size(), prefix) == 0) {
      p.param->frozen = frozen;
      ++n;
    }
  return n;
}

template <typename T>
void zeroGrad(const ParamList<T>& list) {
  for (const auto& p : list) p.param->grad.setZero();
}

// The parameter called `name`, or nullptr.
template <typename T>
Parameter<T>* findParam(const ParamList<T>& list, const std::string& name) {
  for (const auto& p : list)
    if (p.name == name) return p.param;
  return nullptr;
}

}  // namespace fsd::nn
