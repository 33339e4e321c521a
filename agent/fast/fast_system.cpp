#include "agent/fast/fast_system.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "agent/fast/diffusion.h"
#include "agent/nn/sequence.h"
#include "core/error.h"

namespace fsd::agent::fast {

namespace {

template <typename T>
typename nn::DiT<T>::Config ditConfig(const Config& c, int contextDim) {
  typename nn::DiT<T>::Config d;
  d.dim = c.dim;
  d.heads = c.heads;
  d.blocks = c.blocks;
  d.mlpHidden = c.mlp_hidden;
  d.contextDim = contextDim;
  d.freqDim = c.freq_dim;
  d.outDim = c.dim;  // the latent d_f of Algorithm 1; ADD maps it to actions
  d.crossFirst = true;
  return d;
}

const Config& checked(const Config& c, int contextDim) {
  checkConfig(c, "fast system");
  if (contextDim < 1 || contextDim > 4096)
    throw Error("fast system: context width " + std::to_string(contextDim) +
                "; expected 1 to 4096");
  return c;
}

}  // namespace

template <typename T>
FastSystem<T>::FastSystem(const Config& c, int contextDim)
    : sed(checked(c, contextDim).dim),
      aed(c.dim, c.history, c.horizon),
      dit(ditConfig<T>(c, contextDim)),
      add(c.dim),
      config_(c),
      contextDim_(contextDim) {}

template <typename T>
void FastSystem<T>::init(nn::Rng& rng, bool zeroModulation) {
  sed.init(rng);
  aed.init(rng);
  dit.init(rng, zeroModulation);
  add.init(rng);
}

template <typename T>
Mat<T> FastSystem<T>::forward(const Mat<T>& states, const Mat<T>& history, const Mat<T>& noisy,
                              const std::vector<T>& steps, const Mat<T>& context,
                              const nn::Layout& contextLayout, const nn::KeyMask& contextMask) {
  const int B = int(steps.size()), N = config_.history, H = config_.horizon;
  if (states.rows() != kStateDim || states.cols() != B)
    throw std::invalid_argument("fast system: one state column per sample expected");
  samples_ = B;
  const Mat<T> s = sed.forward(states), h = aed.forwardHistory(history);
  const Mat<T> a = aed.forwardChunk(noisy, steps);
  nn::Layout sh;
  const Mat<T> x0 =
      nn::concatTokens(s, nn::Layout::uniform(B, 1), h, nn::Layout::uniform(B, N), &sh);
  const Mat<T> x = nn::concatTokens(x0, sh, a, nn::Layout::uniform(B, H), &layout_);
  const Mat<T> d = dit.forward(x, layout_, steps, context, contextLayout, contextMask);
  nn::Layout chunk;
  return add.forward(nn::sliceTokens(d, layout_, 1 + N, 1 + N + H, &chunk));
}

template <typename T>
typename FastSystem<T>::Grads FastSystem<T>::backward(const Mat<T>& dpred) {
  const int B = samples_, N = config_.history, H = config_.horizon;
  auto g = dit.backward(nn::sliceTokensBackward(add.backward(dpred), layout_, 1 + N, 1 + N + H));
  Mat<T> dsh, da, ds, dh;
  const nn::Layout sh = nn::Layout::uniform(B, 1 + N);
  nn::concatTokensBackward(g.dx, sh, nn::Layout::uniform(B, H), dsh, da);
  nn::concatTokensBackward(dsh, nn::Layout::uniform(B, 1), nn::Layout::uniform(B, N), ds, dh);
  Grads out;
  out.dstates = sed.backward(ds);
  out.dhistory = aed.backwardHistory(dh);
  out.dnoisy = aed.backwardChunk(da);
  out.dcontext = std::move(g.dcontext);
  return out;
}

template <typename T>
void FastSystem<T>::addParams(const std::string& prefix, nn::ParamList<T>& out) {
  sed.addParams(nn::joinName(prefix, "sed"), out);
  aed.addParams(nn::joinName(prefix, "aed"), out);
  dit.addParams(nn::joinName(prefix, "dit"), out);
  add.addParams(nn::joinName(prefix, "add"), out);
}

template <typename T>
void historyInputs(const std::vector<sim::Action>& previous, int history,
                   const Normalizer& actionNorm, Eigen::Ref<Mat<T>> out) {
  out.setZero();
  const int n = std::min(history, int(previous.size()));
  for (int slot = 0; slot < n; ++slot) {
    const ActionVector v = encodeAction(previous[previous.size() - 1 - std::size_t(slot)]);
    actionNorm.normalize(v.data(), out.col(slot).data());
    out(kActionDim, slot) = T(1);
  }
}

template class FastSystem<float>;
template class FastSystem<double>;
template void historyInputs<float>(const std::vector<sim::Action>&, int, const Normalizer&,
                                   Eigen::Ref<Mat<float>>);
template void historyInputs<double>(const std::vector<sim::Action>&, int, const Normalizer&,
                                    Eigen::Ref<Mat<double>>);

// ---------------------------------------------------------------- FastInference

namespace {
std::vector<float> stepValues(const Config& c) {
  std::vector<float> out;
  for (int k : samplingSteps(c.diffusion.train_steps, c.diffusion.sample_steps))
    out.push_back(float(k));
  return out;
}
nn::DiTInference::Config inferConfig(const Config& c) {
  nn::DiTInference::Config ic;
  ic.maxTokens = c.tokens();
  return ic;
}
}  // namespace

namespace {
Config withSampleSteps(Config c, int sampleSteps) {
  if (sampleSteps > 0) c.diffusion.sample_steps = sampleSteps;
  checkConfig(c, "fast system");
  return c;
}
}  // namespace

FastInference::FastInference(const FastSystem<float>& net, const Normalization& normalization,
                             int sampleSteps)
    : config_(withSampleSteps(net.config(), sampleSteps)),
      norm_(normalization),
      sed_(net.sed),
      aed_(net.aed),
      add_(net.add),
      dit_(net.dit, stepValues(config_), inferConfig(config_)),
      steps_(samplingSteps(config_.diffusion.train_steps, config_.diffusion.sample_steps)) {
  if (norm_.action.dims() != kActionDim || norm_.state.dims() != kStateDim)
    throw Error("fast system: normalisation statistics of the wrong sizes");
  const int d = config_.dim;
  for (int k : steps_) alphas_.push_back(alphaBar(k, config_.diffusion.train_steps));
  // The AED's step embedding enters its first layer additively: one column per pass, at build.
  std::vector<float> stepsF(steps_.begin(), steps_.end());
  const Mat<float> emb = nn::sinusoidalEmbedding(stepsF, ActionEncoder<float>::kStepDim);
  const auto& w = aed_.action.fc1.weight.value;  // [dim, kActionDim + kStepDim]
  stepTerms_ = w.rightCols(ActionEncoder<float>::kStepDim) * emb;
  stepTerms_.colwise() += aed_.action.fc1.bias.vec();
  zLow_.resize(kActionDim, 1);
  zHigh_.resize(kActionDim, 1);
  for (int i = 0; i < kActionDim; ++i) {
    const auto u = std::size_t(i);
    zLow_(i) = float((norm_.action.low[u] - norm_.action.mean[u]) / norm_.action.std[u]);
    zHigh_(i) = float((norm_.action.high[u] - norm_.action.mean[u]) / norm_.action.std[u]);
  }
  const int H = config_.horizon;
  tokens_.resize(d, config_.tokens());
  out_.resize(d, H);
  hidden_.resize(d, H);
  x_.resize(kActionDim, H);
  x0_.resize(kActionDim, H);
  history_.resize(ActionEncoder<float>::kHistoryInput, config_.history);
}

void FastInference::setContext(const nn::ConstRef<float>& vlsf, std::uint64_t version) {
  dit_.setContext(vlsf);
  contextVersion_ = version;
  hasContext_ = true;
}

FastInference::Chunk FastInference::sample(const StateVector& state,
                                           const std::vector<sim::Action>& previous,
                                           std::uint64_t seed) {
  begin(state, previous, seed);
  while (passesLeft() > 0) pass();
  return finish();
}

FastInference::Chunk FastInference::sample(const StateVector& state,
                                           const std::vector<sim::Action>& previous,
                                           const nn::ConstRef<float>& noise) {
  begin(state, previous, noise);
  while (passesLeft() > 0) pass();
  return finish();
}

Mat<float> seededNoise(std::uint64_t seed, int horizon) {
  Mat<float> x(kActionDim, horizon);
  Rng rng(seed);
  gaussianNoise(rng, x.data(), int(x.size()));
  return x;
}

Mat<float> FastInference::seededNoise(std::uint64_t seed) const {
  return fast::seededNoise(seed, config_.horizon);
}

void FastInference::begin(const StateVector& state, const std::vector<sim::Action>& previous,
                          std::uint64_t seed) {
  begin(state, previous, seededNoise(seed));
}

void FastInference::begin(const StateVector& state, const std::vector<sim::Action>& previous,
                          const nn::ConstRef<float>& noise) {
  if (noise.rows() != kActionDim || noise.cols() != config_.horizon)
    throw Error("fast system: initial noise of " + std::to_string(noise.rows()) + " x " +
                std::to_string(noise.cols()) + "; expected " + std::to_string(kActionDim) + " x " +
                std::to_string(config_.horizon) + " (action dims x horizon)");
  const int N = config_.history;
  // The state and history tokens do not change between passes: once per call.
  Mat<float> s(kStateDim, 1);
  norm_.state.normalize(state.data(), s.data());
  sed_.mlp.apply(s, tokens_.col(0));
  historyInputs<float>(previous, N, norm_.action, history_);
  aed_.past.apply(history_, tokens_.middleCols(1, N));
  tokens_.middleCols(1, N) += aed_.historyPos.weight.value.topRows(N).transpose();
  x_ = noise;
  pass_ = 0;
  begun_ = true;
}

void FastInference::pass() {
  if (!hasContext_) throw std::logic_error("fast system: setContext before sampling");
  if (!begun_ || passesLeft() <= 0) throw std::logic_error("fast system: pass() outside a call");
  const int N = config_.history, H = config_.horizon, first = 1 + N;
  const int k = pass_;
  const auto& w1 = aed_.action.fc1.weight.value;
  hidden_.noalias() = w1.leftCols(kActionDim) * x_;
  hidden_.colwise() += stepTerms_.col(k);
  aed_.action.act.apply(hidden_);
  aed_.action.fc2.apply(hidden_, tokens_.rightCols(H));
  tokens_.rightCols(H) += aed_.chunkPos.weight.value.topRows(H).transpose();
  dit_.run(k, tokens_, first, out_);
  add_.mlp.apply(out_, x0_);
  // Clean predictions outside the data's range are clipped, as DDPM clips to [-1, 1].
  x0_ = x0_.cwiseMax(zLow_.replicate(1, H)).cwiseMin(zHigh_.replicate(1, H));
  if (k + 1 < int(steps_.size()))
    ddimStep(x_.data(), x0_.data(), alphas_[std::size_t(k)], alphas_[std::size_t(k) + 1],
             int(x_.size()));
  ++pass_;
}

FastInference::Chunk FastInference::finish() const {
  if (!begun_ || passesLeft() != 0) throw std::logic_error("fast system: finish() before K passes");
  const int H = config_.horizon;
  Chunk c;
  c.normalized = x0_;
  for (int h = 0; h < H; ++h) {
    ActionVector v;
    norm_.action.denormalize(x0_.col(h).data(), v.data());
    c.vectors.push_back(v);
    c.actions.push_back(decodeAction(v));
  }
  return c;
}

}  // namespace fsd::agent::fast
