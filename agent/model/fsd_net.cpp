#include "agent/model/fsd_net.h"

namespace fsd::agent::model {

template <typename T>
FsdNet<T>::FsdNet(const Config& c, int vocabSize)
    : slow(c.slow, vocabSize), fast(c.fast, c.slow.dim) {}

template <typename T>
void FsdNet<T>::init(nn::Rng& rng, bool zeroModulation) {
  slow.init(rng);
  fast.init(rng, zeroModulation);
}

template <typename T>
Mat<T> FsdNet<T>::forward(const Batch& b) {
  const Mat<T> vl = slow.forward(b.texts, b.images, b.textOf);
  const int F = int(b.images.cols());
  return fast.forward(b.states, b.history, b.noisy, b.steps, vl,
                      nn::Layout::uniform(F, slow.config().queries));
}

template <typename T>
void FsdNet<T>::backward(const Mat<T>& dpred) {
  slow.backward(fast.backward(dpred).dcontext);
}

template <typename T>
nn::ParamList<T> FsdNet<T>::params() {
  nn::ParamList<T> out;
  slow.addParams("slow", out);
  fast.addParams("fast", out);
  return out;
}

template class FsdNet<float>;
template class FsdNet<double>;

}  // namespace fsd::agent::model
