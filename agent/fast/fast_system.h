// The fast system of FSD-VLN (paper Sec. 3.2, eq. 4, Algorithm 1 "Fast System Workflow"):
// p(a_t..a_{t+H-1} | VL_sf, s_t, a_{<t}) as a diffusion model. One DiT pass sees the sequence
// [state token (SED), N history tokens, H noisy action tokens (AED)]; its blocks alternate
// cross-attention to VL_sf and self-attention, with adaLN on the diffusion step; the chunk
// tokens' outputs go through ADD to the predicted clean chunk.
//
// FastSystem is the trainable network (batches, forward/backward); FastInference samples one
// chunk by K deterministic DDIM passes through nn::DiTInference, with the cross-attention
// keys/values computed once per VL_sf version and every step-dependent term at construction.
#pragma once

#include <cstdint>
#include <vector>

#include "agent/fast/actions.h"
#include "agent/fast/config.h"
#include "agent/fast/encoders.h"
#include "agent/fast/state.h"
#include "agent/nn/blocks.h"
#include "agent/nn/dit_infer.h"

namespace fsd::agent::fast {

template <typename T>
class FastSystem {
 public:
  // contextDim: the width of VL_sf (the slow system's dim). Throws fsd::Error on an impossible
  // config (checkConfig).
  FastSystem(const Config& config, int contextDim);
  // adaLN-Zero as DiT trains: every block starts as the identity.
  void init(nn::Rng& rng, bool zeroModulation = true);

  // Training, B samples: states [kStateDim x B] and history [5 x N B] normalised (see
  // historyInputs), noisy [kActionDim x H B] the noised normalised chunk, steps the diffusion
  // step k of each sample, context VL_sf [contextDim x tokens] per sample (contextLayout).
  // Returns the predicted clean chunk [kActionDim x H B].
  Mat<T> forward(const Mat<T>& states, const Mat<T>& history, const Mat<T>& noisy,
                 const std::vector<T>& steps, const Mat<T>& context,
                 const nn::Layout& contextLayout, const nn::KeyMask& contextMask = {});
  struct Grads {
    Mat<T> dstates, dhistory, dnoisy, dcontext;
  };
  Grads backward(const Mat<T>& dpred);

  // PyTorch-style names under `prefix`: sed.*, aed.*, dit.* (t_embedder, blocks.N,
  // final_layer), add.*.
  void addParams(const std::string& prefix, nn::ParamList<T>& out);
  const Config& config() const { return config_; }
  int contextDim() const { return contextDim_; }

  StateEncoder<T> sed;
  ActionEncoder<T> aed;
  nn::DiT<T> dit;
  ActionDecoder<T> add;

 private:
  Config config_;
  int contextDim_ = 0;
  nn::Layout layout_;
  int samples_ = 0;
};

// The AED's history input for one sample: the last N of `previous` (oldest first), most
// recent in slot 0, each as [normalised action vector, 1]; slots before the first action are
// zeros. Writes [5 x N] into out.
template <typename T>
void historyInputs(const std::vector<sim::Action>& previous, int history,
                   const Normalizer& actionNorm, Eigen::Ref<Mat<T>> out);

// The x^K [kActionDim x horizon] that a call seeded `seed` starts from: Gaussian noise from
// Rng(seed), column by column. It needs no network, only the chunk length.
Mat<float> seededNoise(std::uint64_t seed, int horizon);

class FastInference {
 public:
  // Copies what it needs of the network (the DiT repacked for the inference path), so the
  // network may change or go afterwards. One FastInference per thread. sampleSteps > 0 takes
  // that many DDIM passes instead of the config's K (the K = 1 vs 4 comparison).
  FastInference(const FastSystem<float>& net, const Normalization& normalization,
                int sampleSteps = 0);

  // VL_sf [contextDim x M]: every cross-attention block's keys and values, once per version.
  void setContext(const nn::ConstRef<float>& vlsf, std::uint64_t version = 0);
  std::uint64_t contextVersion() const { return contextVersion_; }
  bool hasContext() const { return hasContext_; }

  struct Chunk {
    Mat<float> normalized;              // [kActionDim x H]: the sampled clean chunk
    std::vector<ActionVector> vectors;  // denormalised, physical units
    std::vector<sim::Action> actions;   // through the threshold table
  };
  // One inference call: K DDIM passes from Gaussian noise drawn from Rng(seed). The same
  // inputs and seed give the same bytes.
  Chunk sample(const StateVector& state, const std::vector<sim::Action>& previous,
               std::uint64_t seed);
  // The same from a given x^K, [kActionDim x H] in normalised units: the only randomness of a
  // call (DDIM with eta = 0 draws nothing after it), so a twin fed the same noise must agree.
  Chunk sample(const StateVector& state, const std::vector<sim::Action>& previous,
               const nn::ConstRef<float>& noise);
  // The x^K that sample(state, previous, seed) starts from (fast::seededNoise at this horizon).
  Mat<float> seededNoise(std::uint64_t seed) const;

  // The same call in pieces, for a caller that may change the context between passes (the
  // dual-system runtime: a VL_sf published in the middle of the K passes serves the rest, as
  // in Algorithm 1): begin(), then pass() until passesLeft() is 0 (setContext allowed in
  // between), then finish(). sample() is exactly that with one context.
  void begin(const StateVector& state, const std::vector<sim::Action>& previous,
             std::uint64_t seed);
  // Throws fsd::Error unless noise is [kActionDim x H].
  void begin(const StateVector& state, const std::vector<sim::Action>& previous,
             const nn::ConstRef<float>& noise);
  void pass();
  int passesLeft() const { return int(steps_.size()) - pass_; }
  Chunk finish() const;

  const std::vector<int>& steps() const { return steps_; }

 private:
  Config config_;
  Normalization norm_;
  StateEncoder<float> sed_;
  ActionEncoder<float> aed_;
  ActionDecoder<float> add_;
  nn::DiTInference dit_;
  std::vector<int> steps_;
  std::vector<double> alphas_;
  Mat<float> stepTerms_;     // [dim x K]: the AED's first layer on the step embedding, + bias
  Mat<float> zLow_, zHigh_;  // the clip range in normalised units [kActionDim x 1]
  Mat<float> tokens_, out_, hidden_, x_, x0_, history_;
  std::uint64_t contextVersion_ = 0;
  bool hasContext_ = false;
  int pass_ = 0;  // passes done since begin()
  bool begun_ = false;
};

}  // namespace fsd::agent::fast
