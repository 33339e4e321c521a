// Both systems as one trainable network: the slow system's VL_sf of each frame is the fast
// system's cross-attention context for that frame's sample, so stage 1 of training (end to
// end) runs one forward and one backward pass through both. Parameters are listed as one model
// file names them: slow.*, fast.sed.*, fast.aed.*, fast.dit.*, fast.add.*.
#pragma once

#include <vector>

#include "agent/fast/fast_system.h"
#include "agent/model/config.h"
#include "agent/slow/slow_system.h"

namespace fsd::agent::model {

template <typename T>
using Mat = nn::Mat<T>;

template <typename T>
class FsdNet {
 public:
  FsdNet(const Config& config, int vocabSize);
  void init(nn::Rng& rng, bool zeroModulation = true);

  // One sample per frame: the slow system's inputs (slow::SlowSystem::forward) and the fast
  // system's (fast::FastSystem::forward) for the same F frames.
  struct Batch {
    std::vector<std::vector<int>> texts;
    Mat<T> images;            // [3 S S x F]
    std::vector<int> textOf;  // F entries
    Mat<T> states;            // [kStateDim x F]
    Mat<T> history;           // [5 x N F]
    Mat<T> noisy;             // [kActionDim x H F]
    std::vector<T> steps;     // F diffusion steps
  };
  // The predicted clean chunks [kActionDim x H F].
  Mat<T> forward(const Batch& batch);
  // Accumulates every parameter's gradient from d loss / d prediction.
  void backward(const Mat<T>& dpred);

  nn::ParamList<T> params();

  slow::SlowSystem<T> slow;
  fast::FastSystem<T> fast;
};

}  // namespace fsd::agent::model
