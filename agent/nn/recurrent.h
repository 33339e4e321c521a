// An LSTM layer (Hochreiter & Schmidhuber; PyTorch's nn.LSTM, one layer, one direction) with
// its backward pass through time, for the recurrent baselines (seq2seq, CMA). Parameters under
// PyTorch's names and shapes — weight_ih [4H, I], weight_hh [4H, H], bias_ih [4H], bias_hh [4H],
// gates in PyTorch's order i, f, g, o:
//   i = s(W_ii x + b_ii + W_hi h + b_hi)   f = s(...)   g = tanh(...)   o = s(...)
//   c' = f * c + i * g                     h' = o * tanh(c')
// A batch is B sequences of one length L, in step order: inputs [I x B] per step.
#pragma once

#include <string>
#include <vector>

#include "agent/nn/param.h"

namespace fsd::nn {

template <typename T>
class Lstm {
 public:
  Lstm() = default;
  Lstm(int input, int hidden);
  // PyTorch's default: every weight and bias U(-1/sqrt(H), 1/sqrt(H)).
  void init(Rng& rng);
  void addParams(const std::string& prefix, ParamList<T>& out);
  int input() const { return input_; }
  int hidden() const { return hidden_; }

  struct State {
    Mat<T> h, c;  // [H x B]
  };
  State zeroState(int batch) const;

  // Training: the hidden output of every step ([H x B] each), from `start`; caches what the
  // backward pass needs.
  std::vector<Mat<T>> forward(const std::vector<Mat<T>>& xs, const State& start);
  struct Grads {
    std::vector<Mat<T>> dxs;  // [I x B] per step
    State dstart;
  };
  // dhs: the loss's gradient on each step's output (same shapes as forward's); dlast: on the
  // final state (zeros when only the outputs are used). Accumulates the parameters' gradients.
  Grads backward(const std::vector<Mat<T>>& dhs, const State& dlast);

  // Inference: one step, no cache; `state` is updated in place.
  void step(const ConstRef<T>& x, State& state) const;

  Parameter<T> weight_ih, weight_hh, bias_ih, bias_hh;

 private:
  int input_ = 0, hidden_ = 0;
  // Per step: the input, the previous state, the gate activations [4H x B] and tanh(c').
  std::vector<Mat<T>> x_, hPrev_, cPrev_, gates_, tanhC_;
};

}  // namespace fsd::nn
