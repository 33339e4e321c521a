// What the layers do, seen from outside: normalisation, masks, ragged batches, names, freezing.
#include <catch2/catch.hpp>

#include "agent/nn/nn.h"
#include "grad_check.h"

using namespace fsd::nn;
using fsd::nn::test::M;
using fsd::nn::test::randomMat;

TEST_CASE("Rng is reproducible and its conversions are in range", "[nn]") {
  Rng a(3), b(3);
  double sum = 0, sq = 0;
  for (int i = 0; i < 20000; ++i) {
    const double u = a.uniform();
    REQUIRE(u == b.uniform());
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    const double n = a.normalPaired();
    b.normalPaired();
    sum += n;
    sq += n * n;
  }
  REQUIRE(std::abs(sum / 20000) < 0.05);
  REQUIRE(std::abs(sq / 20000 - 1.0) < 0.05);
}

TEST_CASE("LayerNorm without affine gives zero mean and unit variance per token", "[nn]") {
  Rng rng(1);
  LayerNorm<double> ln(16, false);
  const M y = ln.forward(randomMat(rng, 16, 5, 4.0));
  for (int c = 0; c < 5; ++c) {
    REQUIRE(std::abs(y.col(c).mean()) < 1e-12);
    REQUIRE(std::abs(y.col(c).squaredNorm() / 16 - 1.0) < 1e-4);
  }
  M y2(16, 5);
  Rng rng2(1);
  ln.apply(randomMat(rng2, 16, 5, 4.0), y2);
  REQUIRE((y2 - y).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("Attention ignores masked keys and samples do not see each other", "[nn]") {
  Rng rng(2);
  MultiHeadAttention<double> attn({8, 2, 0, true});
  attn.init(rng);
  const Layout layout = Layout::fromLengths({3, 2});
  const KeyMask mask = {1, 0, 1, 1, 1};
  M x = randomMat(rng, 8, 5);
  const M y = attn.forward(x, layout, mask);
  // Sample 1 is the same alone as in the batch.
  const M alone = attn.forward(M(x.middleCols(3, 2)), Layout::uniform(1, 2));
  REQUIRE((alone - y.middleCols(3, 2)).cwiseAbs().maxCoeff() < 1e-12);
  // A masked key's values change nothing for the other tokens of its sample.
  M x2 = x;
  x2.col(1).setRandom();
  const M y2 = attn.forward(x2, layout, mask);
  REQUIRE((y2.col(0) - y.col(0)).cwiseAbs().maxCoeff() < 1e-12);
  REQUIRE((y2.col(2) - y.col(2)).cwiseAbs().maxCoeff() < 1e-12);
  REQUIRE((y2.middleCols(3, 2) - y.middleCols(3, 2)).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("Dropout: identity in evaluation, reproducible masks in training", "[nn]") {
  Rng rng(3);
  const M x = randomMat(rng, 50, 40);
  Dropout<double> a(0.25, 7), b(0.25, 7);
  REQUIRE(a.forward(x, false) == x);
  const M ya = a.forward(x, true);
  REQUIRE(ya == b.forward(x, true));
  const double dropped = double((ya.array() == 0).count()) / double(x.size());
  REQUIRE(dropped > 0.2);
  REQUIRE(dropped < 0.3);
}

TEST_CASE("Patch embedding reads patches left to right, top to bottom, in CHW order", "[nn]") {
  PatchEmbedding<double> patch({1, 2, 4, 2, 1});
  patch.weight.value.setOnes();  // each token = the sum of its patch
  M image(8, 1);
  for (int i = 0; i < 8; ++i) image(i, 0) = i;  // row 0: 0 1 2 3, row 1: 4 5 6 7
  const M y = patch.forward(image);
  REQUIRE(y.cols() == 2);
  REQUIRE(y(0, 0) == 0 + 1 + 4 + 5);
  REQUIRE(y(0, 1) == 2 + 3 + 6 + 7);
}

TEST_CASE("Sinusoidal embedding follows DiT: cos half then sin half", "[nn]") {
  const M e = sinusoidalEmbedding(std::vector<double>{2.0}, 4, 10000.0);
  REQUIRE(e(0, 0) == Approx(std::cos(2.0)));
  REQUIRE(e(1, 0) == Approx(std::cos(2.0 * 0.01)));
  REQUIRE(e(2, 0) == Approx(std::sin(2.0)));
  REQUIRE(e(3, 0) == Approx(std::sin(2.0 * 0.01)));
}

TEST_CASE("DiT parameters have PyTorch names and out-by-in shapes and freeze by prefix", "[nn]") {
  DiT<float>::Config c;
  c.dim = 32;
  c.heads = 4;
  c.blocks = 4;
  c.mlpHidden = 64;
  c.contextDim = 48;
  c.freqDim = 16;
  c.outDim = 5;
  DiT<float> dit(c);
  const ParamList<float> params = dit.params();
  Parameter<float>* q = findParam(params, "blocks.3.attn.q.weight");
  REQUIRE(q != nullptr);
  REQUIRE(q->shape == std::vector<std::int64_t>{32, 32});
  REQUIRE(findParam(params, "blocks.2.attn.k.weight")->shape == std::vector<std::int64_t>{32, 48});
  REQUIRE(findParam(params, "blocks.1.attn.k.weight")->shape == std::vector<std::int64_t>{32, 32});
  REQUIRE(findParam(params, "blocks.0.adaLN_modulation.1.bias")->shape ==
          std::vector<std::int64_t>{192});
  REQUIRE(findParam(params, "t_embedder.mlp.0.weight")->shape == std::vector<std::int64_t>{32, 16});
  REQUIRE(findParam(params, "final_layer.linear.weight")->shape ==
          std::vector<std::int64_t>{5, 32});
  // t_embedder: 16*32+32 + 32*32+32; per block: 4 (32*32+32) (two with k/v from 48) + MLP + adaLN.
  const std::int64_t tEmb = 16 * 32 + 32 + 32 * 32 + 32;
  const std::int64_t selfAttn = 4 * (32 * 32 + 32),
                     crossAttn = 2 * (32 * 32 + 32) + 2 * (48 * 32 + 32);
  const std::int64_t mlp = 32 * 64 + 64 + 64 * 32 + 32, ada = 32 * 192 + 192;
  const std::int64_t final = 32 * 64 + 64 + 32 * 5 + 5;
  REQUIRE(countParams(params) == tEmb + 2 * (selfAttn + crossAttn) + 4 * (mlp + ada) + final);
  REQUIRE(freezeByPrefix(params, "blocks.") == 4 * 14);
  REQUIRE(countParams(params, true) == tEmb + final);
  REQUIRE(freezeByPrefix(params, "blocks.", false) == 4 * 14);
  REQUIRE(countParams(params, true) == countParams(params));
}

TEST_CASE("adaLN-Zero: a freshly initialised DiT block is the identity", "[nn]") {
  Rng rng(4);
  DiTBlock<double> block({8, 2, 16, 0, 0, false});
  block.init(rng);
  const M x = randomMat(rng, 8, 3), cond = randomMat(rng, 8, 1);
  REQUIRE(block.forward(x, Layout::uniform(1, 3), cond) == x);
}
