// Transformer blocks built from the layers: a pre-norm encoder block (the slow system's VLM and
// the learning test) and the DiT block with adaLN-Zero conditioning on the diffusion step,
// self- or cross-attention; DiT stacks them, alternating cross- and self-attention blocks, with
// DiT's timestep embedder and final layer. Names follow the DiT reference code.
#pragma once

#include <string>
#include <vector>

#include "agent/nn/attention.h"
#include "agent/nn/layers.h"

namespace fsd::nn {

// x + attn(norm1(x)); then + mlp(norm2(x)).
template <typename T>
class TransformerBlock {
 public:
  struct Config {
    int dim = 128, heads = 4, mlpHidden = 512;
  };
  TransformerBlock() = default;
  explicit TransformerBlock(const Config& config);
  void init(Rng& rng);
  Mat<T> forward(const Mat<T>& x, const Layout& layout, const KeyMask& mask = {});
  Mat<T> backward(const Mat<T>& dy);
  void addParams(const std::string& prefix, ParamList<T>& out);
  void addLinears(const std::string& prefix, LinearList<T>& out);

  LayerNorm<T> norm1, norm2;
  MultiHeadAttention<T> attn;
  Mlp<T> mlp;
};

// DiT block: (shift, scale, gate) x 2 = adaLN_modulation(SiLU(cond)); then
// x + gate1 * attn(modulate(norm1(x))), + gate2 * mlp(modulate(norm2(x))). Norms have no
// affine parameters (eps 1e-6), as in DiT.
template <typename T>
class DiTBlock {
 public:
  struct Config {
    int dim = 256, heads = 4, mlpHidden = 1024;
    int condDim = 0;     // 0 = dim
    int contextDim = 0;  // 0 = dim
    bool cross = false;  // cross-attention to a context instead of self-attention
  };
  DiTBlock() = default;
  explicit DiTBlock(const Config& config);
  // zeroModulation: adaLN-Zero (the block starts as the identity), as DiT trains.
  void init(Rng& rng, bool zeroModulation = true);
  // cond: [condDim x samples]. context, contextLayout and its key mask are used by a cross
  // block only (a self block attends to all tokens of its sample).
  Mat<T> forward(const Mat<T>& x, const Layout& layout, const Mat<T>& cond,
                 const Mat<T>* context = nullptr, const Layout* contextLayout = nullptr,
                 const KeyMask& mask = {});
  struct Grads {
    Mat<T> dx, dcond, dcontext;  // dcontext empty for a self block
  };
  Grads backward(const Mat<T>& dy);
  void addParams(const std::string& prefix, ParamList<T>& out);
  void addLinears(const std::string& prefix, LinearList<T>& out);
  const Config& config() const { return config_; }

  LayerNorm<T> norm1, norm2;
  MultiHeadAttention<T> attn;
  Mlp<T> mlp;
  Linear<T> adaLN;  // "adaLN_modulation.1": condDim -> 6 dim

 private:
  Config config_;
  Activation<T> condAct_{ActivationKind::Silu};
  Modulation<T> mod1_{1}, gate1_{0}, mod2_{1}, gate2_{0};
};

// DiT stack: t -> sinusoidal(freqDim) -> t_embedder.mlp (Linear, SiLU, Linear) = cond; blocks
// (even ones cross-attend when crossFirst); final_layer: adaLN (shift, scale), norm, linear.
template <typename T>
class DiT {
 public:
  struct Config {
    int dim = 256, heads = 4, blocks = 6, mlpHidden = 1024;
    int contextDim = 0;  // 0 = dim
    int freqDim = 256;   // width of the sinusoidal step embedding
    int outDim = 0;      // 0: no final layer, the output is the last block's tokens
    bool crossFirst = true;
  };
  DiT() = default;
  explicit DiT(const Config& config);
  void init(Rng& rng, bool zeroModulation = true);
  // steps: the diffusion step of each sample; mask: over the context tokens.
  Mat<T> forward(const Mat<T>& x, const Layout& layout, const std::vector<T>& steps,
                 const Mat<T>& context, const Layout& contextLayout, const KeyMask& mask = {});
  struct Grads {
    Mat<T> dx, dcontext;
  };
  Grads backward(const Mat<T>& dy);
  void addParams(const std::string& prefix, ParamList<T>& out);
  ParamList<T> params(const std::string& prefix = "");
  LinearList<T> linears(const std::string& prefix = "");
  const Config& config() const { return config_; }
  bool isCross(int block) const { return config_.crossFirst ? block % 2 == 0 : block % 2 == 1; }

  // Exposed for the inference path (dit_infer.h), which reads the weights directly.
  Linear<T> tMlp0, tMlp2;
  std::vector<DiTBlock<T>> blocks;
  LayerNorm<T> finalNorm;
  Linear<T> finalAdaLN, finalLinear;

 private:
  Config config_;
  Activation<T> tAct_{ActivationKind::Silu}, finalCondAct_{ActivationKind::Silu};
  Modulation<T> finalMod_{1};
  Layout layout_;
  int samples_ = 0;
};

}  // namespace fsd::nn
