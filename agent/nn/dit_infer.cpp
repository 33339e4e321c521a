#include "agent/nn/dit_infer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "agent/nn/embedding.h"

namespace fsd::nn {

namespace {

void requireMerged(const Linear<float>& l) {
  if (l.loraRank() > 0)
    throw std::runtime_error("merge the LoRA adapters before building the inference path");
}
PackedWeights pack(const Linear<float>& l) {
  requireMerged(l);
  return packWeights(l.weight.value.data(), l.out(), l.in());
}
Vec<float> biasOf(const Linear<float>& l) {
  return l.hasBias() ? Vec<float>(l.bias.vec()) : Vec<float>::Zero(l.out());
}
// Rows stacked: [a; b; ...] weights of Linears with the same input.
RMat<float> stacked(const std::vector<const Linear<float>*>& ls) {
  RMat<float> w(0, ls.front()->in());
  for (const auto* l : ls) {
    requireMerged(*l);
    RMat<float> next(w.rows() + l->out(), w.cols());
    next << w, l->weight.value;
    w = std::move(next);
  }
  return w;
}
Vec<float> biasStacked(const std::vector<const Linear<float>*>& ls) {
  Vec<float> b(0);
  for (const auto* l : ls) {
    Vec<float> next(b.size() + l->out());
    next << b, biasOf(*l);
    b = std::move(next);
  }
  return b;
}

void gelu(Eigen::Ref<Mat<float>> x) {
  Activation<float>(ActivationKind::Gelu).apply(x);
}

}  // namespace

DiTInference::DiTInference(const DiT<float>& model, const std::vector<float>& steps,
                           const Config& config)
    : steps_(steps), config_(config) {
  const auto& c = model.config();
  dim_ = c.dim;
  heads_ = c.heads;
  hidden_ = c.mlpHidden;
  contextDim_ = c.contextDim > 0 ? c.contextDim : c.dim;
  hasFinal_ = c.outDim > 0;
  outDim_ = hasFinal_ ? c.outDim : c.dim;
  if (dim_ % heads_) throw std::runtime_error("DiT inference: dim must be a multiple of heads");
  const int K = int(steps.size());

  // Step-conditioned terms: cond_k = t_embedder(step_k), then every block's modulation.
  const Mat<float> freq = sinusoidalEmbedding(steps, c.freqDim);
  Mat<float> cond(dim_, K), hidden(dim_, K);
  model.tMlp0.apply(freq, hidden);
  Activation<float>(ActivationKind::Silu).apply(hidden);
  model.tMlp2.apply(hidden, cond);
  Activation<float>(ActivationKind::Silu).apply(cond);  // every adaLN applies SiLU first

  for (std::size_t i = 0; i < model.blocks.size(); ++i) {
    const DiTBlock<float>& mb = model.blocks[i];
    Block b;
    b.cross = mb.config().cross;
    if (b.cross) {
      b.q = prepare(stacked({&mb.attn.q}));
      b.bq = biasOf(mb.attn.q);
      b.kv = prepare(stacked({&mb.attn.k, &mb.attn.v}));
      b.bkv = biasStacked({&mb.attn.k, &mb.attn.v});
      b.kvContext = Mat<float>::Zero(2 * dim_, config.maxContextTokens);
      b.keysT = Mat<float>::Zero(config.maxContextTokens, dim_);
    } else {
      b.q = prepare(stacked({&mb.attn.q, &mb.attn.k, &mb.attn.v}));
      b.bq = biasStacked({&mb.attn.q, &mb.attn.k, &mb.attn.v});
    }
    b.o = prepare(stacked({&mb.attn.o}));
    b.bo = biasOf(mb.attn.o);
    b.fc1 = prepare(stacked({&mb.mlp.fc1}));
    b.b1 = biasOf(mb.mlp.fc1);
    b.fc2 = prepare(stacked({&mb.mlp.fc2}));
    b.b2 = biasOf(mb.mlp.fc2);
    if (mb.adaLN.loraRank() > 0)
      throw std::runtime_error("merge the LoRA adapters before building the inference path");
    b.modulation.resize(6 * dim_, K);
    mb.adaLN.apply(cond, b.modulation);
    blocks_.push_back(std::move(b));
  }
  if (hasFinal_) {
    finalModulation_.resize(2 * dim_, K);
    model.finalAdaLN.apply(cond, finalModulation_);
    finalW_ = pack(model.finalLinear);
    finalB_ = biasOf(model.finalLinear);
  }
  const int T = config.maxTokens;
  h_.resize(dim_, T);
  a_.resize(dim_, T);
  q_.resize(3 * dim_, T);
  o_.resize(dim_, T);
  t_.resize(dim_, T);
  m_.resize(hidden_, T);
  s_.resize(std::max(config.maxContextTokens, T), T);
  f_.resize(outDim_, T);
  maskf_ = Vec<float>::Ones(config.maxContextTokens);
  if (config.bf16)
    scratch_.assign(std::size_t(std::max({dim_, contextDim_, hidden_}) / 2 + 1) *
                        std::size_t(std::max(T, config.maxContextTokens)),
                    0u);
}

DiTInference::Weights DiTInference::prepare(const RMat<float>& w) const {
  Weights out;
  if (config_.bf16)
    out.bf16 = packWeightsBf16(w.data(), int(w.rows()), int(w.cols()));
  else
    out.f32 = packWeights(w.data(), int(w.rows()), int(w.cols()));
  return out;
}

void DiTInference::product(const Weights& w, const float* x, long ldx, int n, float* y, long ldy) {
  if (config_.bf16)
    packedGemmBf16(w.bf16, x, ldx, n, y, ldy, false, scratch_.data());
  else
    packedGemm(w.f32, x, ldx, n, y, ldy, false);
}

void DiTInference::setContext(const ConstRef<float>& context, const KeyMask& mask) {
  const int n = int(context.cols());
  if (n > config_.maxContextTokens || context.rows() != contextDim_)
    throw std::runtime_error("DiT inference: context of " + std::to_string(n) +
                             " tokens of width " + std::to_string(context.rows()) +
                             " does not fit the configuration");
  if (!mask.empty() && int(mask.size()) != n)
    throw std::runtime_error("DiT inference: context mask size differs from the context");
  contextTokens_ = n;
  for (int j = 0; j < n; ++j) maskf_(j) = mask.empty() || mask[std::size_t(j)] ? 1.0f : 0.0f;
  for (Block& b : blocks_) {
    if (!b.cross) continue;
    product(b.kv, context.data(), context.outerStride(), n, b.kvContext.data(),
            b.kvContext.outerStride());
    b.kvContext.leftCols(n).colwise() += b.bkv;
    b.keysT.topRows(n) = b.kvContext.topLeftCorner(dim_, n).transpose();
  }
}

void DiTInference::normModulate(int first, int count, const float* shift, const float* scale) {
  const Eigen::Map<const Vec<float>> sh(shift, dim_), sc(scale, dim_);
  for (int c = first; c < first + count; ++c) {
    const float mean = h_.col(c).mean();
    a_.col(c) = h_.col(c).array() - mean;
    const float r = 1.0f / std::sqrt(a_.col(c).squaredNorm() / float(dim_) + 1e-6f);
    a_.col(c) = (a_.col(c).array() * (r * (sc.array() + 1.0f)) + sh.array()).matrix();
  }
}

namespace {
// Softmax of each column of s[0:nk, 0:nq] over the keys with mask weights (1 / 0).
void softmaxColumns(Mat<float>& s, int nk, int nq, const Vec<float>* maskf) {
  for (int c = 0; c < nq; ++c) {
    auto col = s.col(c).head(nk);
    float best = -std::numeric_limits<float>::infinity();
    if (maskf) {
      for (int r = 0; r < nk; ++r)
        if ((*maskf)(r) > 0) best = std::max(best, col(r));
    } else {
      best = col.maxCoeff();
    }
    if (best == -std::numeric_limits<float>::infinity()) {
      col.setZero();
      continue;
    }
    col = (col.array() - best).exp();
    if (maskf) col.array() *= maskf->head(nk).array();
    col /= col.sum();
  }
}
}  // namespace

void DiTInference::attendCross(Block& b, int q0, int nq) {
  const int dh = dim_ / heads_, nk = contextTokens_;
  const float scale = 1.0f / std::sqrt(float(dh));
  product(b.q, a_.col(q0).data(), a_.outerStride(), nq, q_.data(), q_.outerStride());
  q_.topLeftCorner(dim_, nq).colwise() += b.bq;
  for (int h = 0; h < heads_; ++h) {
    // scores [nk x nq] = K_h^T Q_h, with K_h^T the columns h*dh.. of keysT.
    smallGemm(b.keysT.col(h * dh).data(), b.keysT.outerStride(), nk, dh, q_.data() + h * dh,
              q_.outerStride(), nq, s_.data(), s_.outerStride(), false);
    s_.topLeftCorner(nk, nq) *= scale;
    softmaxColumns(s_, nk, nq, &maskf_);
    smallGemm(b.kvContext.data() + dim_ + h * dh, b.kvContext.outerStride(), dh, nk, s_.data(),
              s_.outerStride(), nq, o_.data() + h * dh, o_.outerStride(), false);
  }
}

void DiTInference::attendSelf(Block& b, int n, int q0, int nq) {
  const int dh = dim_ / heads_;
  const float scale = 1.0f / std::sqrt(float(dh));
  product(b.q, a_.data(), a_.outerStride(), n, q_.data(), q_.outerStride());
  q_.topLeftCorner(3 * dim_, n).colwise() += b.bq;
  for (int h = 0; h < heads_; ++h) {
    const auto Kh = q_.block(dim_ + h * dh, 0, dh, n);
    const auto Qh = q_.block(h * dh, q0, dh, nq);
    s_.topLeftCorner(n, nq).noalias() = (Kh.transpose().lazyProduct(Qh)) * scale;
    softmaxColumns(s_, n, nq, nullptr);
    smallGemm(q_.data() + 2 * dim_ + h * dh, q_.outerStride(), dh, n, s_.data(), s_.outerStride(),
              nq, o_.data() + h * dh, o_.outerStride(), false);
  }
}

void DiTInference::run(int k, const ConstRef<float>& tokens, int outBegin,
                       Eigen::Ref<Mat<float>> out) {
  const int n = int(tokens.cols());
  if (k < 0 || k >= passes()) throw std::runtime_error("DiT inference: no such denoising pass");
  if (n > config_.maxTokens || tokens.rows() != dim_ || outBegin < 0 || outBegin >= n)
    throw std::runtime_error("DiT inference: tokens do not fit the configuration");
  if (out.rows() != outDim_ || out.cols() != n - outBegin)
    throw std::runtime_error("DiT inference: output has the wrong size");
  h_.leftCols(n) = tokens;
  const int d = dim_;
  for (std::size_t bi = 0; bi < blocks_.size(); ++bi) {
    Block& b = blocks_[bi];
    const float* mod = b.modulation.col(k).data();
    // Only the output tokens matter after the last block, so its queries start there.
    const int q0 = bi + 1 == blocks_.size() ? outBegin : 0, nq = n - q0;
    if (b.cross) {
      if (contextTokens_ == 0) throw std::runtime_error("DiT inference: setContext first");
      normModulate(q0, nq, mod, mod + d);
      attendCross(b, q0, nq);
    } else {
      normModulate(0, n, mod, mod + d);
      attendSelf(b, n, q0, nq);
    }
    const Eigen::Map<const Vec<float>> gate1(mod + 2 * d, d), gate2(mod + 5 * d, d);
    product(b.o, o_.data(), o_.outerStride(), nq, t_.data(), t_.outerStride());
    t_.leftCols(nq).colwise() += b.bo;
    h_.middleCols(q0, nq).array() += t_.leftCols(nq).array().colwise() * gate1.array();
    normModulate(q0, nq, mod + 3 * d, mod + 4 * d);
    product(b.fc1, a_.col(q0).data(), a_.outerStride(), nq, m_.data(), m_.outerStride());
    m_.leftCols(nq).colwise() += b.b1;
    gelu(m_.leftCols(nq));
    product(b.fc2, m_.data(), m_.outerStride(), nq, t_.data(), t_.outerStride());
    t_.leftCols(nq).colwise() += b.b2;
    h_.middleCols(q0, nq).array() += t_.leftCols(nq).array().colwise() * gate2.array();
  }
  const int no = n - outBegin;
  if (!hasFinal_) {
    out = h_.middleCols(outBegin, no);
    return;
  }
  const float* fm = finalModulation_.col(k).data();
  normModulate(outBegin, no, fm, fm + d);
  packedGemm(finalW_, a_.col(outBegin).data(), a_.outerStride(), no, f_.data(), f_.outerStride(),
             false);
  out = f_.leftCols(no).colwise() + finalB_;
}

}  // namespace fsd::nn
