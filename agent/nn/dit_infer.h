// The fast system's inference path for a trained DiT (blocks.h), float, one sample: the
// adaLN modulation of every block for each of the K denoising steps is computed once at
// construction (it depends on the step alone), the keys/values of a context once per context,
// and a pass reuses buffers sized at construction, so it allocates nothing. Only the output
// tokens go through the last block's queries, MLP and the final layer. Same results as
// DiT::forward up to float rounding.
#pragma once

#include <vector>

#include "agent/nn/blocks.h"
#include "agent/nn/small_gemm.h"

namespace fsd::nn {

class DiTInference {
 public:
  struct Config {
    int maxTokens = 64;          // state/action/history tokens per pass
    int maxContextTokens = 256;  // vision-language tokens
    // Reduced precision: bfloat16 weights and activations in the weight products (float
    // accumulation, attention and norms in float). Off by default: exact float32 is the
    // reference, and bf16 is used only with its measured error (bench nn) in view.
    bool bf16 = false;
  };
  // steps: the diffusion step value of each denoising pass k = 0..K-1. The model's adapters
  // must be merged (mergeLora) first.
  DiTInference(const DiT<float>& model, const std::vector<float>& steps, const Config& config);
  DiTInference(const DiT<float>& model, const std::vector<float>& steps)
      : DiTInference(model, steps, Config{}) {}

  int passes() const { return int(steps_.size()); }
  int outDim() const { return outDim_; }
  // Keys and values of every cross-attention block for this context [contextDim x n]; valid
  // until the next call. mask: one entry per context token (empty = all).
  void setContext(const ConstRef<float>& context, const KeyMask& mask = {});
  // One pass at step index k over one sample's tokens [dim x n]: out receives the outputs of
  // tokens [outBegin, n), [outDim x (n - outBegin)] (outDim = dim without a final layer).
  void run(int k, const ConstRef<float>& tokens, int outBegin, Eigen::Ref<Mat<float>> out);

 private:
  struct Weights {  // one of the two, per Config::bf16
    PackedWeights f32;
    PackedWeightsBf16 bf16;
  };
  struct Block {
    bool cross = false;
    Weights q;   // cross: q only; self: q, k, v stacked [3 dim x dim]
    Weights kv;  // cross: k, v stacked [2 dim x contextDim], applied in setContext
    Weights o, fc1, fc2;
    Vec<float> bq, bkv, bo, b1, b2;
    Mat<float> modulation;  // [6 dim x K]
    Mat<float> kvContext;   // cross: [2 dim x maxContext]
    Mat<float> keysT;       // cross: [maxContext x dim], keys transposed for the score product
  };
  Weights prepare(const RMat<float>& w) const;
  void product(const Weights& w, const float* x, long ldx, int n, float* y, long ldy);
  void normModulate(int first, int count, const float* shift, const float* scale);
  void attendCross(Block& b, int q0, int nq);
  void attendSelf(Block& b, int n, int q0, int nq);

  std::vector<float> steps_;
  Config config_;
  int dim_ = 0, heads_ = 0, hidden_ = 0, contextDim_ = 0, outDim_ = 0, contextTokens_ = 0;
  std::vector<Block> blocks_;
  Mat<float> finalModulation_;  // [2 dim x K]
  PackedWeights finalW_;
  Vec<float> finalB_;
  bool hasFinal_ = false;
  Vec<float> maskf_;  // 1 = key may be attended to
  // Buffers reused by every pass.
  Mat<float> h_, a_, q_, o_, t_, m_, s_, f_;
  std::vector<std::uint32_t> scratch_;  // bf16 pairs of a product's input
};

}  // namespace fsd::nn
