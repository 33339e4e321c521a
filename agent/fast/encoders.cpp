#include "agent/fast/encoders.h"

#include <stdexcept>

#include "agent/fast/actions.h"
#include "agent/fast/state.h"

namespace fsd::agent::fast {

template <typename T>
Mlp3<T>::Mlp3(int in, int hidden, int out) : fc1(in, hidden), fc2(hidden, out) {}

template <typename T>
void Mlp3<T>::init(nn::Rng& rng) {
  fc1.init(rng);
  fc2.init(rng);
}

template <typename T>
Mat<T> Mlp3<T>::forward(const Mat<T>& x) {
  return fc2.forward(act.forward(fc1.forward(x)));
}

template <typename T>
Mat<T> Mlp3<T>::backward(const Mat<T>& dy) {
  return fc1.backward(act.backward(fc2.backward(dy)));
}

template <typename T>
void Mlp3<T>::apply(const nn::ConstRef<T>& x, Eigen::Ref<Mat<T>> y) const {
  Mat<T> h(fc1.out(), x.cols());
  fc1.apply(x, h);
  act.apply(h);
  fc2.apply(h, y);
}

template <typename T>
void Mlp3<T>::addParams(const std::string& prefix, nn::ParamList<T>& out) {
  fc1.addParams(nn::joinName(prefix, "fc1"), out);
  fc2.addParams(nn::joinName(prefix, "fc2"), out);
}

template <typename T>
StateEncoder<T>::StateEncoder(int dim) : mlp(kStateDim, dim, dim) {}

template <typename T>
ActionDecoder<T>::ActionDecoder(int dim) : mlp(dim, dim, kActionDim) {}

template <typename T>
ActionEncoder<T>::ActionEncoder(int dim, int history, int horizon)
    : action(kActionDim + kStepDim, dim, dim),
      past(kHistoryInput, dim, dim),
      chunkPos(horizon, dim),
      historyPos(history, dim),
      history_(history),
      horizon_(horizon) {}

template <typename T>
void ActionEncoder<T>::init(nn::Rng& rng) {
  action.init(rng);
  past.init(rng);
  chunkPos.init(rng);
  historyPos.init(rng);
}

template <typename T>
Mat<T> ActionEncoder<T>::forwardChunk(const Mat<T>& noisy, const std::vector<T>& steps) {
  const int B = int(steps.size()), H = horizon_;
  if (noisy.rows() != kActionDim || noisy.cols() != Eigen::Index(B) * H)
    throw std::invalid_argument("AED: noisy chunk of the wrong size");
  const Mat<T> emb = nn::sinusoidalEmbedding(steps, kStepDim);
  Mat<T> in(kActionDim + kStepDim, noisy.cols());
  in.topRows(kActionDim) = noisy;
  for (int s = 0; s < B; ++s)
    for (int h = 0; h < H; ++h) in.col(Eigen::Index(s) * H + h).bottomRows(kStepDim) = emb.col(s);
  return chunkPos.forward(action.forward(in), nn::Layout::uniform(B, H));
}

template <typename T>
Mat<T> ActionEncoder<T>::backwardChunk(const Mat<T>& dy) {
  return action.backward(chunkPos.backward(dy)).topRows(kActionDim);
}

template <typename T>
Mat<T> ActionEncoder<T>::forwardHistory(const Mat<T>& history) {
  if (history.rows() != kHistoryInput || history.cols() % history_)
    throw std::invalid_argument("AED: history of the wrong size");
  const int B = int(history.cols() / history_);
  return historyPos.forward(past.forward(history), nn::Layout::uniform(B, history_));
}

template <typename T>
Mat<T> ActionEncoder<T>::backwardHistory(const Mat<T>& dy) {
  return past.backward(historyPos.backward(dy));
}

template <typename T>
void ActionEncoder<T>::addParams(const std::string& prefix, nn::ParamList<T>& out) {
  action.addParams(nn::joinName(prefix, "action"), out);
  past.addParams(nn::joinName(prefix, "history"), out);
  chunkPos.addParams(nn::joinName(prefix, "chunk_pos"), out);
  historyPos.addParams(nn::joinName(prefix, "history_pos"), out);
}

template class Mlp3<float>;
template class Mlp3<double>;
template class StateEncoder<float>;
template class StateEncoder<double>;
template class ActionEncoder<float>;
template class ActionEncoder<double>;
template class ActionDecoder<float>;
template class ActionDecoder<double>;

}  // namespace fsd::agent::fast
