#include "agent/baselines/nets.h"

#include "agent/fast/state.h"
#include "core/error.h"
#include "sim/actions.h"

namespace fsd::agent::baselines {

namespace {

template <typename T>
std::vector<Mat<T>> columns(const Mat<T>& m) {
  std::vector<Mat<T>> out;
  for (Eigen::Index c = 0; c < m.cols(); ++c) out.push_back(m.col(c));
  return out;
}

template <typename T>
Mat<T> stack(const std::vector<Mat<T>>& cols) {
  Mat<T> m(cols.empty() ? 0 : cols[0].rows(), Eigen::Index(cols.size()));
  for (std::size_t c = 0; c < cols.size(); ++c) m.col(Eigen::Index(c)) = cols[c];
  return m;
}

template <typename T>
nn::MultiHeadAttention<T> attention(int dim, int contextDim) {
  typename nn::MultiHeadAttention<T>::Config c;
  c.dim = dim;
  c.heads = 1;
  c.contextDim = contextDim;
  return nn::MultiHeadAttention<T>(c);
}

}  // namespace

template <typename T>
RecurrentNet<T>::RecurrentNet(const Config& c, int vocabSize)
    : config_(c),
      cma_(c.kind == Kind::Cma),
      patches_((c.image_size / c.patch) * (c.image_size / c.patch)),
      tokEmbed(vocabSize, c.dim),
      actionEmbed(kStartAction + 1, c.dim),
      textLstm(c.dim, c.hidden),
      lstm1(3 * c.dim, c.hidden),
      patchEmbed({3, c.image_size, c.image_size, c.patch, c.dim}),
      patchAct(nn::ActivationKind::Gelu),
      projAct(nn::ActivationKind::Gelu),
      stateFc(fast::kStateDim, c.dim),
      proj(2 * c.hidden, c.hidden),
      out(c.hidden, sim::kActionCount),
      textAttn(attention<T>(c.hidden, c.hidden)),
      visAttn(attention<T>(c.hidden, c.dim)) {
  if (!isRecurrent(c.kind))
    throw Error(std::string("RecurrentNet: policy '") + toString(c.kind) + "' is not recurrent");
  checkConfig(c, "baseline config");
  if (cma_) lstm2 = nn::Lstm<T>(3 * c.hidden + c.dim, c.hidden);
}

template <typename T>
void RecurrentNet<T>::init(nn::Rng& rng) {
  // PyTorch's nn.Embedding default, N(0, 1), as the reference agents have it: with the
  // transformers' 0.02 the instruction reaches cma's logits ~1000x weaker than the frame at
  // initialisation, and training stays at the instruction-blind solution (measured).
  tokEmbed.init(rng, 1.0);
  actionEmbed.init(rng, 1.0);
  textLstm.init(rng);
  lstm1.init(rng);
  patchEmbed.init(rng);
  stateFc.init(rng);
  out.init(rng);
  textAttn.init(rng);
  if (cma_) {
    lstm2.init(rng);
    visAttn.init(rng);
  } else {
    proj.init(rng);
  }
}

template <typename T>
nn::ParamList<T> RecurrentNet<T>::params() {
  nn::ParamList<T> l;
  const std::string p = toString(config_.kind);
  tokEmbed.addParams(p + ".tok_embed", l);
  textLstm.addParams(p + ".text_lstm", l);
  patchEmbed.addParams(p + ".patch_embed", l);
  actionEmbed.addParams(p + ".action_embed", l);
  stateFc.addParams(p + ".state_fc", l);
  if (cma_) {
    lstm1.addParams(p + ".state_lstm", l);
    textAttn.addParams(p + ".text_attn", l);
    visAttn.addParams(p + ".visual_attn", l);
    lstm2.addParams(p + ".decoder", l);
  } else {
    lstm1.addParams(p + ".decoder", l);
    textAttn.addParams(p + ".attn", l);
    proj.addParams(p + ".proj", l);
  }
  out.addParams(p + ".out", l);
  return l;
}

// [pooled patches; previous action; state] per waypoint; patchOut_ keeps the patch features.
template <typename T>
Mat<T> RecurrentNet<T>::inputs(const Mat<T>& images, const Mat<T>& states,
                               const std::vector<int>& previous) {
  const int L = int(images.cols()), D = config_.dim, P = patches_;
  patchOut_ = patchAct.forward(patchEmbed.forward(images));
  Mat<T> x(3 * D, L);
  for (int t = 0; t < L; ++t) x.col(t).head(D) = patchOut_.middleCols(t * P, P).rowwise().mean();
  x.middleRows(D, D) = actionEmbed.forward(previous);
  x.bottomRows(D) = stateFc.forward(states);
  return x;
}

template <typename T>
Mat<T> RecurrentNet<T>::forward(const EpisodeInputs<T>& in) {
  const int L = int(in.images.cols()), H = config_.hidden;
  if (L == 0 || int(in.states.cols()) != L || int(in.previous.size()) != L)
    throw Error("RecurrentNet::forward: inputs of different lengths");
  steps_ = L;
  enc_ = stack(textLstm.forward(columns(tokEmbed.forward(in.tokens)), textLstm.zeroState(1)));
  const Mat<T> x = inputs(in.images, in.states, in.previous);
  h1_ = stack(lstm1.forward(columns(x), lstm1.zeroState(1)));
  const nn::Layout one = nn::Layout::uniform(1, L), text = nn::Layout::uniform(1, int(enc_.cols()));
  attText_ = textAttn.forward(h1_, one, enc_, text);
  if (!cma_) {
    Mat<T> cat(2 * H, L);
    cat.topRows(H) = attText_;
    cat.bottomRows(H) = h1_;
    return out.forward(projAct.forward(proj.forward(cat)));
  }
  const Mat<T> vis = visAttn.forward(attText_, nn::Layout::uniform(L, 1), patchOut_,
                                     nn::Layout::uniform(L, patches_));
  Mat<T> x2(3 * H + config_.dim, L);
  x2.topRows(H) = attText_;
  x2.middleRows(H, H) = vis;
  x2.middleRows(2 * H, H) = h1_;
  x2.bottomRows(config_.dim) = x.middleRows(config_.dim, config_.dim);
  return out.forward(stack(lstm2.forward(columns(x2), lstm2.zeroState(1))));
}

template <typename T>
void RecurrentNet<T>::backward(const Mat<T>& dlogits) {
  const int L = steps_, H = config_.hidden, D = config_.dim, P = patches_;
  Mat<T> dh1, dattText, dpatch = Mat<T>::Zero(D, Eigen::Index(P) * L);
  Mat<T> daction = Mat<T>::Zero(D, L);
  if (!cma_) {
    const Mat<T> dcat = proj.backward(projAct.backward(out.backward(dlogits)));
    dattText = dcat.topRows(H);
    dh1 = dcat.bottomRows(H);
  } else {
    const Mat<T> dh2 = out.backward(dlogits);
    const Mat<T> dx2 = stack(lstm2.backward(columns(dh2), lstm2.zeroState(1)).dxs);
    dattText = dx2.topRows(H);
    dh1 = dx2.middleRows(2 * H, H);
    daction = dx2.bottomRows(D);
    dattText += visAttn.backward(dx2.middleRows(H, H));
    dpatch += visAttn.contextGrad();
  }
  dh1 += textAttn.backward(dattText);
  const Mat<T> denc = textAttn.contextGrad();
  const Mat<T> dx = stack(lstm1.backward(columns(dh1), lstm1.zeroState(1)).dxs);
  for (int t = 0; t < L; ++t) dpatch.middleCols(t * P, P).colwise() += dx.col(t).head(D) / T(P);
  patchEmbed.backward(patchAct.backward(dpatch));
  actionEmbed.backward(dx.middleRows(D, D) + daction);
  stateFc.backward(dx.bottomRows(D));
  tokEmbed.backward(stack(textLstm.backward(columns(denc), textLstm.zeroState(1)).dxs));
}

template <typename T>
void RecurrentNet<T>::begin(const std::vector<int>& tokens) {
  enc_ = stack(textLstm.forward(columns(tokEmbed.forward(tokens)), textLstm.zeroState(1)));
  s1_ = lstm1.zeroState(1);
  if (cma_) s2_ = lstm2.zeroState(1);
}

template <typename T>
Mat<T> RecurrentNet<T>::step(const Mat<T>& image, const Mat<T>& state, int previous) {
  const int H = config_.hidden, D = config_.dim;
  const Mat<T> x = inputs(image, state, {previous});
  lstm1.step(x, s1_);
  const nn::Layout one = nn::Layout::uniform(1, 1), text = nn::Layout::uniform(1, int(enc_.cols()));
  const Mat<T> att = textAttn.forward(s1_.h, one, enc_, text);
  if (!cma_) {
    Mat<T> cat(2 * H, 1);
    cat.topRows(H) = att;
    cat.bottomRows(H) = s1_.h;
    return out.forward(projAct.forward(proj.forward(cat)));
  }
  const Mat<T> vis = visAttn.forward(att, one, patchOut_, nn::Layout::uniform(1, patches_));
  Mat<T> x2(3 * H + D, 1);
  x2.topRows(H) = att;
  x2.middleRows(H, H) = vis;
  x2.middleRows(2 * H, H) = s1_.h;
  x2.bottomRows(D) = x.middleRows(D, D);
  lstm2.step(x2, s2_);
  return out.forward(s2_.h);
}

// ------------------------------------------------------------------------- reactive

template <typename T>
ReactiveNet<T>::ReactiveNet(const Config& c, int vocabSize)
    : slow(c.slow, vocabSize),
      config_(c),
      fc1(c.slow.dim + fast::kStateDim, c.head_hidden),
      fc2(c.head_hidden, sim::kActionCount) {
  if (c.kind != Kind::Reactive)
    throw Error(std::string("ReactiveNet: policy '") + toString(c.kind) + "' is not reactive");
  checkConfig(c, "baseline config");
}

template <typename T>
void ReactiveNet<T>::init(nn::Rng& rng) {
  slow.init(rng);
  fc1.init(rng);
  fc2.init(rng);
}

template <typename T>
nn::ParamList<T> ReactiveNet<T>::params() {
  nn::ParamList<T> l;
  slow.addParams("slow", l);
  fc1.addParams("head.fc1", l);
  fc2.addParams("head.fc2", l);
  return l;
}

template <typename T>
Mat<T> ReactiveNet<T>::pooled(const Mat<T>& vl) const {
  const int M = config_.slow.queries, W = int(vl.cols()) / M;
  Mat<T> p(vl.rows(), W);
  for (int s = 0; s < W; ++s) p.col(s) = vl.middleCols(s * M, M).rowwise().mean();
  return p;
}

template <typename T>
Mat<T> ReactiveNet<T>::forward(const std::vector<int>& tokens, const Mat<T>& images,
                               const Mat<T>& states) {
  const int W = int(images.cols()), D = config_.slow.dim;
  const Mat<T> vl = slow.forward({tokens}, images, std::vector<int>(std::size_t(W), 0));
  Mat<T> in(D + fast::kStateDim, W);
  in.topRows(D) = pooled(vl);
  in.bottomRows(fast::kStateDim) = states;
  return fc2.forward(act.forward(fc1.forward(in)));
}

template <typename T>
void ReactiveNet<T>::backward(const Mat<T>& dlogits) {
  const int M = config_.slow.queries, D = config_.slow.dim, W = int(dlogits.cols());
  const Mat<T> din = fc1.backward(act.backward(fc2.backward(dlogits)));
  Mat<T> dvl(D, Eigen::Index(M) * W);
  for (int s = 0; s < W; ++s) dvl.middleCols(s * M, M).colwise() = din.col(s).head(D) / T(M);
  slow.backward(dvl);
}

template <typename T>
Mat<T> ReactiveNet<T>::logits(const slow::TextCache<T>& text, const slow::RgbView& frame,
                              const Mat<T>& state) const {
  const int D = config_.slow.dim;
  Mat<T> in(D + fast::kStateDim, 1);
  in.topRows(D) = pooled(slow.encodeFrame(text, frame));
  in.bottomRows(fast::kStateDim) = state;
  Mat<T> h(fc1.out(), 1);
  fc1.apply(in, h);
  act.apply(h);
  Mat<T> y(fc2.out(), 1);
  fc2.apply(h, y);
  return y;
}

template class RecurrentNet<float>;
template class RecurrentNet<double>;
template class ReactiveNet<float>;
template class ReactiveNet<double>;

}  // namespace fsd::agent::baselines
