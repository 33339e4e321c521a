// LoRA fine-tuning over a model's Linear layers (layers.h holds the adapter itself): choose the
// layers by name, train only the adapters, merge them into the base weights for inference.
#pragma once

#include <string>
#include <vector>

#include "agent/nn/layers.h"

namespace fsd::nn {

struct LoraConfig {
  int rank = 8;
  double alpha = 16;  // the paper's alpha; scale = alpha / rank
  // A layer is adapted when its name ends with one of these (`blocks.3.attn.q` ends with
  // "attn.q"); empty = every Linear.
  std::vector<std::string> targets = {"attn.q", "attn.k", "attn.v", "attn.o"};
};

// Adds adapters to the matching layers (in list order, so one seed gives one initialisation);
// returns how many layers were adapted.
template <typename T>
int addLora(const LinearList<T>& layers, const LoraConfig& config, Rng& rng);

// Folds every adapter into its base weight; outputs stay the same, the adapter names vanish.
template <typename T>
void mergeLora(const LinearList<T>& layers);

// Freezes every parameter that is not an adapter and unfreezes the adapters; returns the
// number of trainable tensors.
template <typename T>
int freezeAllButLora(const ParamList<T>& params);

}  // namespace fsd::nn
