// The core learns: a two-block transformer reverses sequences of 8 tokens over 16 symbols.
#include <catch2/catch.hpp>

#include "agent/nn/nn.h"

using namespace fsd::nn;

namespace {

struct Reverser {
  static constexpr int kVocab = 16, kLength = 8, kDim = 64;
  TokenEmbedding<float> tok{kVocab, kDim};
  PositionEmbedding<float> pos{kLength, kDim};
  std::vector<TransformerBlock<float>> blocks;
  LayerNorm<float> norm{kDim};
  Linear<float> head{kDim, kVocab};

  explicit Reverser(std::uint64_t seed) {
    for (int b = 0; b < 2; ++b) blocks.emplace_back(TransformerBlock<float>::Config{kDim, 4, 128});
    Rng rng(seed);
    tok.init(rng, 1.0);
    pos.init(rng, 1.0);
    for (auto& b : blocks) b.init(rng);
    head.init(rng);
  }
  ParamList<float> params() {
    ParamList<float> out;
    tok.addParams("tok_embed", out);
    pos.addParams("pos_embed", out);
    for (std::size_t b = 0; b < blocks.size(); ++b)
      blocks[b].addParams("blocks." + std::to_string(b), out);
    norm.addParams("norm", out);
    head.addParams("head", out);
    return out;
  }
  Mat<float> forward(const std::vector<int>& ids, const Layout& layout) {
    Mat<float> h = pos.forward(tok.forward(ids), layout);
    for (auto& b : blocks) h = b.forward(h, layout);
    return head.forward(norm.forward(h));
  }
  void backward(const Mat<float>& dlogits) {
    Mat<float> d = norm.backward(head.backward(dlogits));
    for (std::size_t b = blocks.size(); b-- > 0;) d = blocks[b].backward(d);
    tok.backward(pos.backward(d));
  }
};

void makeBatch(Rng& rng, int samples, std::vector<int>& ids, std::vector<int>& targets) {
  ids.assign(std::size_t(samples) * Reverser::kLength, 0);
  targets.assign(ids.size(), 0);
  for (int s = 0; s < samples; ++s) {
    for (int j = 0; j < Reverser::kLength; ++j)
      ids[std::size_t(s * Reverser::kLength + j)] = int(rng.next() % Reverser::kVocab);
    for (int j = 0; j < Reverser::kLength; ++j)
      targets[std::size_t(s * Reverser::kLength + j)] =
          ids[std::size_t(s * Reverser::kLength + Reverser::kLength - 1 - j)];
  }
}

// Trains from `seed` and returns the held-out token accuracy.
double trainReverser(std::uint64_t seed, int steps, RMat<float>* headWeights = nullptr) {
  Reverser model(seed);
  ParamList<float> params = model.params();
  AdamW<float>::Config oc;
  oc.lr = 3e-3;
  AdamW<float> opt(params, oc);
  Rng data(seed + 1);
  const int batch = 64;
  const Layout layout = Layout::uniform(batch, Reverser::kLength);
  std::vector<int> ids, targets;
  for (int step = 0; step < steps; ++step) {
    makeBatch(data, batch, ids, targets);
    zeroGrad(params);
    Mat<float> dlogits;
    softmaxCrossEntropy(model.forward(ids, layout), targets, &dlogits);
    model.backward(dlogits);
    clipGradNorm(params, 1.0);
    opt.step(warmupCosineLr(step, steps / 10, steps, oc.lr, 1e-5));
  }
  if (headWeights) *headWeights = model.head.weight.value;
  Rng heldOut(seed + 1000);
  const int evalSamples = 512;
  makeBatch(heldOut, evalSamples, ids, targets);
  const auto predicted =
      argmaxColumns(model.forward(ids, Layout::uniform(evalSamples, Reverser::kLength)));
  int correct = 0;
  for (std::size_t i = 0; i < predicted.size(); ++i) correct += predicted[i] == targets[i];
  return double(correct) / double(predicted.size());
}

}  // namespace

TEST_CASE("A two-block transformer learns to reverse sequences", "[nn][learning]") {
  const double accuracy = trainReverser(42, 600);
  INFO("held-out token accuracy " << accuracy);
  REQUIRE(accuracy >= 0.95);
}

TEST_CASE("Training twice from the same seed gives identical weights", "[nn][learning]") {
  RMat<float> a, b, c;
  trainReverser(5, 20, &a);
  trainReverser(5, 20, &b);
  trainReverser(6, 20, &c);
  REQUIRE(a == b);
  REQUIRE(a != c);
}
