#include "agent/nn/blocks.h"

#include <stdexcept>

#include "agent/nn/embedding.h"

namespace fsd::nn {

// ---------------------------------------------------------------- TransformerBlock

template <typename T>
TransformerBlock<T>::TransformerBlock(const Config& c)
    : norm1(c.dim), norm2(c.dim), attn({c.dim, c.heads, 0, true}), mlp(c.dim, c.mlpHidden) {}

template <typename T>
void TransformerBlock<T>::init(Rng& rng) {
  attn.init(rng);
  mlp.init(rng);
}

template <typename T>
Mat<T> TransformerBlock<T>::forward(const Mat<T>& x, const Layout& layout, const KeyMask& mask) {
  Mat<T> x1 = x + attn.forward(norm1.forward(x), layout, mask);
  return x1 + mlp.forward(norm2.forward(x1));
}

template <typename T>
Mat<T> TransformerBlock<T>::backward(const Mat<T>& dy) {
  Mat<T> dx1 = dy + norm2.backward(mlp.backward(dy));
  return dx1 + norm1.backward(attn.backward(dx1));
}

template <typename T>
void TransformerBlock<T>::addParams(const std::string& prefix, ParamList<T>& out) {
  norm1.addParams(joinName(prefix, "norm1"), out);
  attn.addParams(joinName(prefix, "attn"), out);
  norm2.addParams(joinName(prefix, "norm2"), out);
  mlp.addParams(joinName(prefix, "mlp"), out);
}

template <typename T>
void TransformerBlock<T>::addLinears(const std::string& prefix, LinearList<T>& out) {
  attn.addLinears(joinName(prefix, "attn"), out);
  mlp.addLinears(joinName(prefix, "mlp"), out);
}

// ---------------------------------------------------------------- DiTBlock

template <typename T>
DiTBlock<T>::DiTBlock(const Config& c)
    : norm1(c.dim, false, 1e-6),
      norm2(c.dim, false, 1e-6),
      attn({c.dim, c.heads, c.cross ? c.contextDim : 0, true}),
      mlp(c.dim, c.mlpHidden),
      adaLN(c.condDim > 0 ? c.condDim : c.dim, 6 * c.dim),
      config_(c) {}

template <typename T>
void DiTBlock<T>::init(Rng& rng, bool zeroModulation) {
  attn.init(rng);
  mlp.init(rng);
  adaLN.init(rng);
  if (zeroModulation) {
    adaLN.weight.value.setZero();
    adaLN.bias.value.setZero();
  }
}

template <typename T>
Mat<T> DiTBlock<T>::forward(const Mat<T>& x, const Layout& layout, const Mat<T>& cond,
                            const Mat<T>* context, const Layout* contextLayout,
                            const KeyMask& mask) {
  if (config_.cross && (!context || !contextLayout))
    throw std::runtime_error("a cross-attention DiT block needs a context");
  const int d = config_.dim;
  const Mat<T> m = adaLN.forward(condAct_.forward(cond));
  const Mat<T> none;
  const Mat<T> h = mod1_.forward(norm1.forward(x), m.middleRows(d, d), m.middleRows(0, d), layout);
  const Mat<T> a = config_.cross ? attn.forward(h, layout, *context, *contextLayout, mask)
                                 : attn.forward(h, layout);
  const Mat<T> x1 = x + gate1_.forward(a, m.middleRows(2 * d, d), none, layout);
  const Mat<T> g =
      mod2_.forward(norm2.forward(x1), m.middleRows(4 * d, d), m.middleRows(3 * d, d), layout);
  return x1 + gate2_.forward(mlp.forward(g), m.middleRows(5 * d, d), none, layout);
}

template <typename T>
typename DiTBlock<T>::Grads DiTBlock<T>::backward(const Mat<T>& dy) {
  const int d = config_.dim;
  auto gg2 = gate2_.backward(dy);
  Mat<T> dm(6 * d, gg2.dscale.cols());  // d loss / d modulation, chunk by chunk
  dm.middleRows(5 * d, d) = gg2.dscale;
  auto gm2 = mod2_.backward(mlp.backward(gg2.dx));
  dm.middleRows(3 * d, d) = gm2.dshift;
  dm.middleRows(4 * d, d) = gm2.dscale;
  Mat<T> dx1 = dy + norm2.backward(gm2.dx);
  auto gg1 = gate1_.backward(dx1);
  dm.middleRows(2 * d, d) = gg1.dscale;
  Grads g;
  auto gm1 = mod1_.backward(attn.backward(gg1.dx));
  if (config_.cross) g.dcontext = attn.contextGrad();
  dm.middleRows(0, d) = gm1.dshift;
  dm.middleRows(d, d) = gm1.dscale;
  g.dx = dx1 + norm1.backward(gm1.dx);
  g.dcond = condAct_.backward(adaLN.backward(dm));
  return g;
}

template <typename T>
void DiTBlock<T>::addParams(const std::string& prefix, ParamList<T>& out) {
  attn.addParams(joinName(prefix, "attn"), out);
  mlp.addParams(joinName(prefix, "mlp"), out);
  adaLN.addParams(joinName(prefix, "adaLN_modulation.1"), out);
}

template <typename T>
void DiTBlock<T>::addLinears(const std::string& prefix, LinearList<T>& out) {
  attn.addLinears(joinName(prefix, "attn"), out);
  mlp.addLinears(joinName(prefix, "mlp"), out);
  out.push_back({joinName(prefix, "adaLN_modulation.1"), &adaLN});
}

// ---------------------------------------------------------------- DiT

template <typename T>
DiT<T>::DiT(const Config& c)
    : tMlp0(c.freqDim, c.dim),
      tMlp2(c.dim, c.dim),
      finalNorm(c.dim, false, 1e-6),
      finalAdaLN(c.dim, 2 * c.dim),
      finalLinear(c.dim, c.outDim > 0 ? c.outDim : 1),
      config_(c) {
  for (int b = 0; b < c.blocks; ++b) {
    typename DiTBlock<T>::Config bc;
    bc.dim = c.dim;
    bc.heads = c.heads;
    bc.mlpHidden = c.mlpHidden;
    bc.contextDim = c.contextDim;
    bc.cross = isCross(b);
    blocks.emplace_back(bc);
  }
}

template <typename T>
void DiT<T>::init(Rng& rng, bool zeroModulation) {
  tMlp0.init(rng);
  tMlp2.init(rng);
  for (auto& b : blocks) b.init(rng, zeroModulation);
  finalAdaLN.init(rng);
  finalLinear.init(rng);
  if (zeroModulation) {
    finalAdaLN.weight.value.setZero();
    finalAdaLN.bias.value.setZero();
  }
}

template <typename T>
Mat<T> DiT<T>::forward(const Mat<T>& x, const Layout& layout, const std::vector<T>& steps,
                       const Mat<T>& context, const Layout& contextLayout, const KeyMask& mask) {
  if (int(steps.size()) != layout.samples())
    throw std::runtime_error("DiT: one diffusion step per sample expected");
  layout_ = layout;
  const Mat<T> cond =
      tMlp2.forward(tAct_.forward(tMlp0.forward(sinusoidalEmbedding(steps, config_.freqDim))));
  Mat<T> h = x;
  for (std::size_t b = 0; b < blocks.size(); ++b)
    h = blocks[b].forward(h, layout, cond, &context, &contextLayout, mask);
  if (config_.outDim <= 0) return h;
  const int d = config_.dim;
  const Mat<T> m = finalAdaLN.forward(finalCondAct_.forward(cond));
  return finalLinear.forward(
      finalMod_.forward(finalNorm.forward(h), m.middleRows(d, d), m.middleRows(0, d), layout));
}

template <typename T>
typename DiT<T>::Grads DiT<T>::backward(const Mat<T>& dy) {
  const int d = config_.dim;
  Grads g;
  Mat<T> dh, dcond;
  if (config_.outDim > 0) {
    auto gm = finalMod_.backward(finalLinear.backward(dy));
    Mat<T> dm(2 * d, gm.dscale.cols());
    dm.middleRows(0, d) = gm.dshift;
    dm.middleRows(d, d) = gm.dscale;
    dcond = finalCondAct_.backward(finalAdaLN.backward(dm));
    dh = finalNorm.backward(gm.dx);
  } else {
    dh = dy;
  }
  for (std::size_t b = blocks.size(); b-- > 0;) {
    auto bg = blocks[b].backward(dh);
    dh = std::move(bg.dx);
    if (dcond.size() == 0)
      dcond = bg.dcond;
    else
      dcond += bg.dcond;
    if (bg.dcontext.size() > 0) {
      if (g.dcontext.size() == 0)
        g.dcontext = bg.dcontext;
      else
        g.dcontext += bg.dcontext;
    }
  }
  tMlp0.backward(tAct_.backward(tMlp2.backward(dcond)));
  g.dx = std::move(dh);
  return g;
}

template <typename T>
void DiT<T>::addParams(const std::string& prefix, ParamList<T>& out) {
  tMlp0.addParams(joinName(prefix, "t_embedder.mlp.0"), out);
  tMlp2.addParams(joinName(prefix, "t_embedder.mlp.2"), out);
  for (std::size_t b = 0; b < blocks.size(); ++b)
    blocks[b].addParams(joinName(prefix, "blocks." + std::to_string(b)), out);
  if (config_.outDim > 0) {
    finalAdaLN.addParams(joinName(prefix, "final_layer.adaLN_modulation.1"), out);
    finalLinear.addParams(joinName(prefix, "final_layer.linear"), out);
  }
}

template <typename T>
ParamList<T> DiT<T>::params(const std::string& prefix) {
  ParamList<T> out;
  addParams(prefix, out);
  return out;
}

template <typename T>
LinearList<T> DiT<T>::linears(const std::string& prefix) {
  LinearList<T> out;
  out.push_back({joinName(prefix, "t_embedder.mlp.0"), &tMlp0});
  out.push_back({joinName(prefix, "t_embedder.mlp.2"), &tMlp2});
  for (std::size_t b = 0; b < blocks.size(); ++b)
    blocks[b].addLinears(joinName(prefix, "blocks." + std::to_string(b)), out);
  if (config_.outDim > 0) {
    out.push_back({joinName(prefix, "final_layer.adaLN_modulation.1"), &finalAdaLN});
    out.push_back({joinName(prefix, "final_layer.linear"), &finalLinear});
  }
  return out;
}

template class TransformerBlock<float>;
template class TransformerBlock<double>;
template class DiTBlock<float>;
template class DiTBlock<double>;
template class DiT<float>;
template class DiT<double>;

}  // namespace fsd::nn
