#include "agent/slow/slow_system.h"

#include <cmath>

#include "agent/nn/sequence.h"
#include "core/error.h"

namespace fsd::agent::slow {

namespace {

using nn::ConstRef;
using nn::Layout;

// x: any matrix expression (a Mat or a block of one).
template <typename T, typename X>
Mat<T> applyLinear(const nn::Linear<T>& l, const X& x) {
  Mat<T> y(l.out(), x.cols());
  l.apply(x, y);
  return y;
}

template <typename T, typename X>
Mat<T> applyNorm(const nn::LayerNorm<T>& n, const X& x) {
  Mat<T> y(x.rows(), x.cols());
  n.apply(x, y);
  return y;
}

template <typename T, typename X>
Mat<T> applyMlp(const nn::Mlp<T>& m, const X& x) {
  Mat<T> h = applyLinear(m.fc1, x);
  m.act.apply(h);
  return applyLinear(m.fc2, h);
}

// Multi-head attention of queries Q [dim x nq] over keys K and values V [dim x nk], already
// projected: the inference form of MultiHeadAttention's attend, with its softmax.
template <typename T>
Mat<T> attend(const Mat<T>& Q, const Mat<T>& K, const Mat<T>& V, int heads) {
  const int dh = int(Q.rows()) / heads;
  const T scale = T(1) / std::sqrt(T(dh));
  Mat<T> out(Q.rows(), Q.cols()), scores;
  for (int h = 0; h < heads; ++h) {
    scores.noalias() = scale * (K.middleRows(h * dh, dh).transpose() * Q.middleRows(h * dh, dh));
    nn::maskedColumnSoftmax<T>(scores, {}, 0);
    out.middleRows(h * dh, dh).noalias() = V.middleRows(h * dh, dh) * scores;
  }
  return out;
}

// Self-attention of tokens [0, nq) over all tokens of x (normalised input h); adds the output.
template <typename T>
void selfAttend(const nn::MultiHeadAttention<T>& a, const Mat<T>& h, int nq, Mat<T>& x) {
  const Mat<T> q = applyLinear(a.q, h.leftCols(nq));
  const Mat<T> k = applyLinear(a.k, h), v = applyLinear(a.v, h);
  x.leftCols(nq) += applyLinear(a.o, attend<T>(q, k, v, a.config().heads));
}

}  // namespace

template <typename T>
nn::Vec<T> imageColumn(const RgbView& f, int size) {
  if (f.width != size || f.height != size || !f.data)
    throw Error("frame of " + std::to_string(f.width) + "x" + std::to_string(f.height) +
                " pixels; the slow system takes " + std::to_string(size) + "x" +
                std::to_string(size) + " RGB frames");
  const long stride = f.stride > 0 ? f.stride : 3L * f.width;
  nn::Vec<T> col(3L * size * size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      for (int c = 0; c < 3; ++c)
        col(long(c) * size * size + long(y) * size + x) =
            T(f.data[y * stride + 3L * x + c]) / T(127.5) - T(1);
  return col;
}

// ---------------------------------------------------------------- FusionBlock

template <typename T>
FusionBlock<T>::FusionBlock(int dim, int heads, int mlpHidden)
    : norm1(dim),
      norm2(dim),
      norm3(dim),
      selfAttn({dim, heads, 0, true}),
      crossAttn({dim, heads, 0, true}),
      mlp(dim, mlpHidden) {}

template <typename T>
void FusionBlock<T>::init(nn::Rng& rng) {
  selfAttn.init(rng);
  crossAttn.init(rng);
  mlp.init(rng);
}

template <typename T>
Mat<T> FusionBlock<T>::forward(const Mat<T>& x, const Layout& layout, const Mat<T>& text,
                               const Layout& textLayout) {
  Mat<T> x1 = x + selfAttn.forward(norm1.forward(x), layout);
  Mat<T> x2 = x1 + crossAttn.forward(norm2.forward(x1), layout, text, textLayout);
  return x2 + mlp.forward(norm3.forward(x2));
}

template <typename T>
typename FusionBlock<T>::Grads FusionBlock<T>::backward(const Mat<T>& dy) {
  Grads g;
  const Mat<T> dx2 = dy + norm3.backward(mlp.backward(dy));
  const Mat<T> dx1 = dx2 + norm2.backward(crossAttn.backward(dx2));
  g.dtext = crossAttn.contextGrad();
  g.dx = dx1 + norm1.backward(selfAttn.backward(dx1));
  return g;
}

template <typename T>
void FusionBlock<T>::addParams(const std::string& prefix, nn::ParamList<T>& out) {
  norm1.addParams(nn::joinName(prefix, "norm1"), out);
  selfAttn.addParams(nn::joinName(prefix, "self_attn"), out);
  norm2.addParams(nn::joinName(prefix, "norm2"), out);
  crossAttn.addParams(nn::joinName(prefix, "cross_attn"), out);
  norm3.addParams(nn::joinName(prefix, "norm3"), out);
  mlp.addParams(nn::joinName(prefix, "mlp"), out);
}

// ---------------------------------------------------------------- SlowSystem

template <typename T>
SlowSystem<T>::SlowSystem(const Config& c, int vocabSize) : config_(c), vocabSize_(vocabSize) {
  checkConfig(c, "slow system");
  if (vocabSize < 5 || vocabSize > 1000000)
    throw Error("slow system: vocabulary of " + std::to_string(vocabSize) +
                " tokens; expected 5 (the special tokens) to 1000000");
  tokEmbed = nn::TokenEmbedding<T>(vocabSize, c.dim);
  textPos = nn::PositionEmbedding<T>(c.max_text_tokens, c.dim);
  for (int b = 0; b < c.text_blocks; ++b)
    textBlocks.emplace_back(typename nn::TransformerBlock<T>::Config{c.dim, c.heads, c.mlp_hidden});
  textNorm = nn::LayerNorm<T>(c.dim);
  patchEmbed = nn::PatchEmbedding<T>({3, c.image_size, c.image_size, c.patch, c.dim});
  imagePos = nn::PositionEmbedding<T>(c.patches(), c.dim);
  queries.resize({c.queries, c.dim});
  for (int b = 0; b < c.fusion_blocks; ++b) fusionBlocks.emplace_back(c.dim, c.heads, c.mlp_hidden);
  outNorm = nn::LayerNorm<T>(c.dim);
  numEmbed = nn::Linear<T>(kNumberFeatures, c.dim, false);
  tokenFeatures_ = Mat<T>::Zero(kNumberFeatures, vocabSize);
}

template <typename T>
nn::Vec<T> numberFeatures(double v) {
  nn::Vec<T> f(kNumberFeatures);
  const double twoPi = 6.283185307179586;
  f << T(1), T(v / 100), T(std::sin(twoPi * v / 20)), T(std::cos(twoPi * v / 20)),
      T(std::sin(twoPi * v / 50)), T(std::cos(twoPi * v / 50)), T(std::sin(twoPi * v / 200)),
      T(std::cos(twoPi * v / 200));
  return f;
}

template <typename T>
void SlowSystem<T>::setTokenValues(const std::vector<double>& values) {
  if (int(values.size()) != vocabSize_)
    throw Error("slow system: " + std::to_string(values.size()) +
                " token values for a vocabulary of " + std::to_string(vocabSize_));
  tokenFeatures_.setZero();
  for (int id = 0; id < vocabSize_; ++id)
    if (std::isfinite(values[std::size_t(id)]))
      tokenFeatures_.col(id) = numberFeatures<T>(values[std::size_t(id)]);
}

template <typename T>
Mat<T> SlowSystem<T>::numberColumns(const std::vector<int>& ids) const {
  Mat<T> f(kNumberFeatures, Eigen::Index(ids.size()));
  for (std::size_t j = 0; j < ids.size(); ++j) f.col(Eigen::Index(j)) = tokenFeatures_.col(ids[j]);
  return f;
}

template <typename T>
void SlowSystem<T>::init(nn::Rng& rng) {
  tokEmbed.init(rng);
  textPos.init(rng);
  for (auto& b : textBlocks) b.init(rng);
  patchEmbed.init(rng);
  imagePos.init(rng);
  // Queries as embeddings: N(0, 0.02), the scale of the tokens they sit beside.
  for (Eigen::Index i = 0; i < queries.value.size(); ++i)
    queries.value.data()[i] = T(0.02 * rng.normalPaired());
  for (auto& b : fusionBlocks) b.init(rng);
}

template <typename T>
void SlowSystem<T>::checkIds(const std::vector<int>& ids) const {
  if (ids.empty() || int(ids.size()) > config_.max_text_tokens)
    throw Error("slow system: an instruction of " + std::to_string(ids.size()) +
                " tokens; expected 1 to max_text_tokens (" +
                std::to_string(config_.max_text_tokens) + ")");
  for (int id : ids)
    if (id < 0 || id >= vocabSize_)
      throw Error("slow system: token id " + std::to_string(id) + " outside the vocabulary of " +
                  std::to_string(vocabSize_));
}

template <typename T>
Mat<T> SlowSystem<T>::forward(const std::vector<std::vector<int>>& texts, const Mat<T>& images,
                              const std::vector<int>& textOf) {
  const int M = config_.queries, P = config_.patches(), d = config_.dim;
  frames_ = int(images.cols());
  if (int(textOf.size()) != frames_) throw Error("slow system: one text index per frame expected");
  std::vector<int> ids, lengths;
  for (const auto& t : texts) {
    checkIds(t);
    ids.insert(ids.end(), t.begin(), t.end());
    lengths.push_back(int(t.size()));
  }
  textLayout_ = Layout::fromLengths(lengths);
  Mat<T> t =
      textPos.forward(tokEmbed.forward(ids) + numEmbed.forward(numberColumns(ids)), textLayout_);
  for (auto& b : textBlocks) t = b.forward(t, textLayout_);
  const Mat<T> text = textNorm.forward(t);

  // Each frame's context is its instruction's tokens (copied; the backward pass sums back).
  textOf_ = textOf;
  std::vector<int> contextLengths;
  for (int s : textOf) {
    if (s < 0 || s >= textLayout_.samples())
      throw Error("slow system: frame text index " + std::to_string(s) + " out of range");
    contextLengths.push_back(textLayout_.length(s));
  }
  contextLayout_ = Layout::fromLengths(contextLengths);
  Mat<T> context(d, contextLayout_.tokens());
  for (int f = 0; f < frames_; ++f)
    context.middleCols(contextLayout_.begin(f), contextLayout_.length(f)) =
        text.middleCols(textLayout_.begin(textOf[std::size_t(f)]), contextLayout_.length(f));

  const Layout patchLayout = Layout::uniform(frames_, P), queryLayout = Layout::uniform(frames_, M);
  const Mat<T> patches = imagePos.forward(patchEmbed.forward(images), patchLayout);
  Mat<T> q(d, Eigen::Index(M) * frames_);
  for (int f = 0; f < frames_; ++f)
    q.middleCols(Eigen::Index(f) * M, M) = queries.value.transpose();
  Mat<T> x = nn::concatTokens(q, queryLayout, patches, patchLayout, &tokenLayout_);
  for (auto& b : fusionBlocks) x = b.forward(x, tokenLayout_, context, contextLayout_);
  Layout vlLayout;
  return outNorm.forward(nn::sliceTokens(x, tokenLayout_, 0, M, &vlLayout));
}

template <typename T>
Mat<T> SlowSystem<T>::backward(const Mat<T>& dvl) {
  const int M = config_.queries, P = config_.patches(), d = config_.dim;
  Mat<T> dx = nn::sliceTokensBackward(outNorm.backward(dvl), tokenLayout_, 0, M);
  Mat<T> dcontext = Mat<T>::Zero(d, contextLayout_.tokens());
  for (std::size_t b = fusionBlocks.size(); b-- > 0;) {
    auto g = fusionBlocks[b].backward(dx);
    dx = std::move(g.dx);
    dcontext += g.dtext;
  }
  Mat<T> dq, dp;
  nn::concatTokensBackward(dx, Layout::uniform(frames_, M), Layout::uniform(frames_, P), dq, dp);
  if (!queries.frozen)
    for (int f = 0; f < frames_; ++f)
      queries.grad += dq.middleCols(Eigen::Index(f) * M, M).transpose();
  const Mat<T> dimages = patchEmbed.backward(imagePos.backward(dp));

  Mat<T> dtext = Mat<T>::Zero(d, textLayout_.tokens());
  for (int f = 0; f < frames_; ++f)
    dtext.middleCols(textLayout_.begin(textOf_[std::size_t(f)]), contextLayout_.length(f)) +=
        dcontext.middleCols(contextLayout_.begin(f), contextLayout_.length(f));
  Mat<T> dt = textNorm.backward(dtext);
  for (std::size_t b = textBlocks.size(); b-- > 0;) dt = textBlocks[b].backward(dt);
  const Mat<T> dembed = textPos.backward(dt);
  tokEmbed.backward(dembed);
  numEmbed.backward(dembed);
  return dimages;
}

template <typename T>
TextCache<T> SlowSystem<T>::encodeText(const std::vector<int>& ids) const {
  checkIds(ids);
  const int L = int(ids.size());
  Mat<T> x(config_.dim, L);
  for (int j = 0; j < L; ++j)
    x.col(j) =
        (tokEmbed.weight.value.row(ids[std::size_t(j)]) + textPos.weight.value.row(j)).transpose() +
        numEmbed.weight.value * tokenFeatures_.col(ids[std::size_t(j)]);
  for (const auto& b : textBlocks) {
    selfAttend(b.attn, applyNorm(b.norm1, x), L, x);
    x += applyMlp(b.mlp, applyNorm(b.norm2, x));
  }
  TextCache<T> c;
  c.text = applyNorm(textNorm, x);
  for (const auto& b : fusionBlocks) {
    c.keys.push_back(applyLinear(b.crossAttn.k, c.text));
    c.values.push_back(applyLinear(b.crossAttn.v, c.text));
  }
  return c;
}

template <typename T>
Mat<T> SlowSystem<T>::encodeFrame(const TextCache<T>& text, const RgbView& frame) const {
  const int M = config_.queries, P = config_.patches(), S = config_.image_size, p = config_.patch;
  if (int(text.keys.size()) != config_.fusion_blocks)
    throw Error("slow system: the text cache comes from another model");
  // Patches straight from the bytes, in PatchEmbedding's [C, P, P] order.
  const nn::Vec<T> image = imageColumn<T>(frame, S);
  Mat<T> cols(3 * p * p, P);
  const int perRow = S / p;
  for (int k = 0; k < P; ++k) {
    const int py = (k / perRow) * p, px = (k % perRow) * p;
    int r = 0;
    for (int c = 0; c < 3; ++c)
      for (int y = 0; y < p; ++y)
        for (int xx = 0; xx < p; ++xx)
          cols(r++, k) = image(long(c) * S * S + long(py + y) * S + px + xx);
  }
  Mat<T> x(config_.dim, M + P);
  x.leftCols(M) = queries.value.transpose();
  x.rightCols(P).noalias() = patchEmbed.weight.value * cols;
  x.rightCols(P).colwise() += patchEmbed.bias.vec();
  x.rightCols(P) += imagePos.weight.value.transpose();
  for (std::size_t b = 0; b < fusionBlocks.size(); ++b) {
    const FusionBlock<T>& fb = fusionBlocks[b];
    // After the last block only the query tokens are read: the patches stop at its keys.
    const int nq = b + 1 == fusionBlocks.size() ? M : M + P;
    selfAttend(fb.selfAttn, applyNorm(fb.norm1, x), nq, x);
    const Mat<T> q = applyLinear(fb.crossAttn.q, applyNorm(fb.norm2, x.leftCols(nq)));
    x.leftCols(nq) += applyLinear(
        fb.crossAttn.o, attend<T>(q, text.keys[b], text.values[b], fb.crossAttn.config().heads));
    x.leftCols(nq) += applyMlp(fb.mlp, applyNorm(fb.norm3, x.leftCols(nq)));
  }
  return applyNorm(outNorm, x.leftCols(M));
}

template <typename T>
void SlowSystem<T>::addParams(const std::string& prefix, nn::ParamList<T>& out) {
  tokEmbed.addParams(nn::joinName(prefix, "tok_embed"), out);
  numEmbed.addParams(nn::joinName(prefix, "num_embed"), out);
  textPos.addParams(nn::joinName(prefix, "text_pos"), out);
  for (std::size_t b = 0; b < textBlocks.size(); ++b)
    textBlocks[b].addParams(nn::joinName(prefix, "text_blocks." + std::to_string(b)), out);
  textNorm.addParams(nn::joinName(prefix, "text_norm"), out);
  patchEmbed.addParams(nn::joinName(prefix, "patch_embed.proj"), out);
  imagePos.addParams(nn::joinName(prefix, "image_pos"), out);
  out.push_back({nn::joinName(prefix, "queries"), &queries});
  for (std::size_t b = 0; b < fusionBlocks.size(); ++b)
    fusionBlocks[b].addParams(nn::joinName(prefix, "fusion_blocks." + std::to_string(b)), out);
  outNorm.addParams(nn::joinName(prefix, "out_norm"), out);
}

template nn::Vec<float> numberFeatures<float>(double);
template nn::Vec<double> numberFeatures<double>(double);
template nn::Vec<float> imageColumn<float>(const RgbView&, int);
template nn::Vec<double> imageColumn<double>(const RgbView&, int);
template class FusionBlock<float>;
template class FusionBlock<double>;
template class SlowSystem<float>;
template class SlowSystem<double>;

}  // namespace fsd::agent::slow
