// Operations on token sequences of a batch (tensor.h's Layout): per-sample concatenation and
// slicing, and mean pooling, each with its backward pass. A residual add needs no helper: it is
// Eigen's `x + f(x)`, and its backward sends dy to both branches.
#pragma once

#include "agent/nn/tensor.h"

namespace fsd::nn {

// Per sample s: [a_s, b_s]. `out` receives the layout of the result.
template <typename T>
Mat<T> concatTokens(const Mat<T>& a, const Layout& la, const Mat<T>& b, const Layout& lb,
                    Layout* out);
// The backward of concatTokens: splits dy back into da and db.
template <typename T>
void concatTokensBackward(const Mat<T>& dy, const Layout& la, const Layout& lb, Mat<T>& da,
                          Mat<T>& db);

// Tokens [begin, end) of every sample (each sample must be at least `end` long).
template <typename T>
Mat<T> sliceTokens(const Mat<T>& x, const Layout& layout, int begin, int end, Layout* out);
template <typename T>
Mat<T> sliceTokensBackward(const Mat<T>& dy, const Layout& layout, int begin, int end);

// Mean over each sample's tokens: [dim x samples].
template <typename T>
Mat<T> meanPool(const Mat<T>& x, const Layout& layout);
template <typename T>
Mat<T> meanPoolBackward(const Mat<T>& dy, const Layout& layout);

}  // namespace fsd::nn
