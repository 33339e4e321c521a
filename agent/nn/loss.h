// Losses with their gradients: softmax cross-entropy over logit columns and mean squared error.
#pragma once

#include <vector>

#include "agent/nn/tensor.h"

namespace fsd::nn {

// Mean over tokens of -log softmax(logits)[target]; targets < 0 are ignored. dlogits (same
// size as logits) receives d loss / d logits.
template <typename T>
T softmaxCrossEntropy(const Mat<T>& logits, const std::vector<int>& targets, Mat<T>* dlogits);

// mean((pred - target)^2) over all entries; dpred receives its gradient.
template <typename T>
T mseLoss(const Mat<T>& pred, const Mat<T>& target, Mat<T>* dpred);

// Index of the largest entry of each column.
template <typename T>
std::vector<int> argmaxColumns(const Mat<T>& m);

}  // namespace fsd::nn
