// The learned baselines' networks, each with a training path (forward over a batch, backward
// accumulating every parameter's gradient) and an inference path. What they see is what fsd
// sees (agent/runtime/policy.h): the instruction, the frame at each waypoint, the state s_t
// (fast/state.h, normalised) and, for the recurrent ones, the previous action; the output is
// the next primitive's 8 logits (sim::actionId order).
//
//   seq2seq (Anderson et al., Room-to-Room 2018, as AerialVLN uses it): an LSTM encodes the
//     instruction's token embeddings; a decoder LSTM takes, at each step, the frame's pooled
//     patch features, the previous action's embedding and the state's; its output attends over
//     the instruction encoding, and [attended; output] -> GELU layer -> logits.
//   cma (Krantz et al., VLN-CE 2020, as AerialVLN uses it): a state LSTM over the same inputs;
//     its output attends over the instruction; the attended instruction attends over the
//     frame's patch features (spatial); a second LSTM over [instruction, visual, state LSTM
//     output, previous action] -> logits.
//   reactive (OpenFly's approach at our scale): fsd's slow system, VL_sf mean-pooled over its M
//     tokens with the state -> MLP -> logits; one frame, no history, no diffusion.
// Parameters carry PyTorch-style names under seq2seq.*, cma.* and (reactive) slow.*, head.*.
#pragma once

#include <vector>

#include "agent/baselines/config.h"
#include "agent/nn/attention.h"
#include "agent/nn/embedding.h"
#include "agent/nn/recurrent.h"
#include "agent/slow/slow_system.h"

namespace fsd::agent::baselines {

template <typename T>
using Mat = nn::Mat<T>;

// The action embedding's extra row: "no previous action" at the first waypoint.
inline constexpr int kStartAction = 8;

// One episode, teacher-forced: L waypoints.
template <typename T>
struct EpisodeInputs {
  std::vector<int> tokens;    // <bos> words <eos>
  Mat<T> images;              // [3 S S x L] (slow::imageColumn)
  Mat<T> states;              // [kStateDim x L], normalised
  std::vector<int> previous;  // L action ids, kStartAction at waypoint 0
};

template <typename T>
class RecurrentNet {
 public:
  RecurrentNet(const Config& config, int vocabSize);
  void init(nn::Rng& rng);
  nn::ParamList<T> params();
  const Config& config() const { return config_; }

  // The logits of every waypoint, [8 x L].
  Mat<T> forward(const EpisodeInputs<T>& in);
  void backward(const Mat<T>& dlogits);

  // Inference step by step, equal to forward's columns to float rounding. The layers cache as
  // in training, so a policy flies its own copy of the net.
  void begin(const std::vector<int>& tokens);
  Mat<T> step(const Mat<T>& image, const Mat<T>& state, int previous);  // [8 x 1]

 private:
  Mat<T> inputs(const Mat<T>& images, const Mat<T>& states, const std::vector<int>& previous);
  Config config_;
  bool cma_;
  int patches_;
  nn::TokenEmbedding<T> tokEmbed, actionEmbed;
  nn::Lstm<T> textLstm, lstm1, lstm2;  // lstm1: seq2seq's decoder, cma's state LSTM
  nn::PatchEmbedding<T> patchEmbed;
  nn::Activation<T> patchAct, projAct;
  nn::Linear<T> stateFc, proj, out;             // proj: seq2seq only
  nn::MultiHeadAttention<T> textAttn, visAttn;  // visAttn: cma only
  // Caches of the training pass (and of begin()).
  Mat<T> enc_, patchOut_, h1_, attText_;
  int steps_ = 0;
  typename nn::Lstm<T>::State s1_, s2_;
};

template <typename T>
class ReactiveNet {
 public:
  ReactiveNet(const Config& config, int vocabSize);
  void init(nn::Rng& rng);
  nn::ParamList<T> params();

  // W frames of one instruction: logits [8 x W].
  Mat<T> forward(const std::vector<int>& tokens, const Mat<T>& images, const Mat<T>& states);
  void backward(const Mat<T>& dlogits);
  // Inference (const, any thread): one frame.
  Mat<T> logits(const slow::TextCache<T>& text, const slow::RgbView& frame,
                const Mat<T>& state) const;

  slow::SlowSystem<T> slow;

 private:
  Mat<T> pooled(const Mat<T>& vl) const;
  Config config_;
  nn::Linear<T> fc1, fc2;
  nn::Activation<T> act;
};

}  // namespace fsd::agent::baselines
