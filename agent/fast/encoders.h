// The fast system's three MLP parts (paper Sec. 3.2: "three distinct multilayer perceptrons"):
// SED, the state encoder; AED, the action encoder (the noisy chunk with its diffusion-step
// embedding, and the last N actions); ADD, the action decoder. Activations are SiLU, as the
// GR00T action head they follow.
#pragma once

#include <string>
#include <vector>

#include "agent/nn/embedding.h"
#include "agent/nn/layers.h"

namespace fsd::agent::fast {

template <typename T>
using Mat = nn::Mat<T>;

// fc1 -> SiLU -> fc2, any input and output widths (nn::Mlp keeps one width).
template <typename T>
class Mlp3 {
 public:
  Mlp3() = default;
  Mlp3(int in, int hidden, int out);
  void init(nn::Rng& rng);
  Mat<T> forward(const Mat<T>& x);
  Mat<T> backward(const Mat<T>& dy);
  // Cache-free inference: y = mlp(x), y sized [out x cols of x].
  void apply(const nn::ConstRef<T>& x, Eigen::Ref<Mat<T>> y) const;
  void addParams(const std::string& prefix, nn::ParamList<T>& out);

  nn::Linear<T> fc1, fc2;
  nn::Activation<T> act{nn::ActivationKind::Silu};
};

// SED: normalised state features [kStateDim x B] -> one state token per sample [dim x B].
template <typename T>
class StateEncoder {
 public:
  StateEncoder() = default;
  explicit StateEncoder(int dim);
  void init(nn::Rng& rng) { mlp.init(rng); }
  Mat<T> forward(const Mat<T>& states) { return mlp.forward(states); }
  Mat<T> backward(const Mat<T>& dy) { return mlp.backward(dy); }
  void addParams(const std::string& prefix, nn::ParamList<T>& out) { mlp.addParams(prefix, out); }

  Mlp3<T> mlp;
};

// AED. Chunk: each step h of a sample's noisy normalised chunk, with the sinusoidal embedding
// (kStepDim wide) of the sample's diffusion step, -> MLP -> + chunk position h. History: each of
// the last N actions as [normalised action vector, 1] (or zeros before the first action) ->
// MLP -> + history slot (slot 0 the most recent).
template <typename T>
class ActionEncoder {
 public:
  static constexpr int kStepDim = 32;
  static constexpr int kHistoryInput = 5;  // kActionDim + the "there was an action" flag

  ActionEncoder() = default;
  ActionEncoder(int dim, int history, int horizon);
  void init(nn::Rng& rng);
  // noisy: [kActionDim x H B]; steps: one per sample. Returns [dim x H B].
  Mat<T> forwardChunk(const Mat<T>& noisy, const std::vector<T>& steps);
  Mat<T> backwardChunk(const Mat<T>& dy);  // d loss / d noisy
  // history: [kHistoryInput x N B]. Returns [dim x N B].
  Mat<T> forwardHistory(const Mat<T>& history);
  Mat<T> backwardHistory(const Mat<T>& dy);  // d loss / d history
  void addParams(const std::string& prefix, nn::ParamList<T>& out);
  int history() const { return history_; }
  int horizon() const { return horizon_; }

  Mlp3<T> action, past;
  nn::PositionEmbedding<T> chunkPos, historyPos;

 private:
  int history_ = 0, horizon_ = 0;
};

// ADD: the DiT's output tokens of the chunk [dim x H B] -> clean normalised actions
// [kActionDim x H B].
template <typename T>
class ActionDecoder {
 public:
  ActionDecoder() = default;
  explicit ActionDecoder(int dim);
  void init(nn::Rng& rng) { mlp.init(rng); }
  Mat<T> forward(const Mat<T>& tokens) { return mlp.forward(tokens); }
  Mat<T> backward(const Mat<T>& dy) { return mlp.backward(dy); }
  void addParams(const std::string& prefix, nn::ParamList<T>& out) { mlp.addParams(prefix, out); }

  Mlp3<T> mlp;
};

}  // namespace fsd::agent::fast
