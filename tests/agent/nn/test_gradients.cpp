// Every layer's backward pass against finite differences (grad_check.h).
#include <catch2/catch.hpp>

#include "agent/nn/nn.h"
#include "grad_check.h"

using namespace fsd::nn;
using fsd::nn::test::GradCheck;
using fsd::nn::test::M;
using fsd::nn::test::randomize;
using fsd::nn::test::randomMat;

TEST_CASE("Linear gradients, with and without bias", "[nn][grad]") {
  for (bool bias : {true, false}) {
    Rng rng(1);
    Linear<double> lin(5, 3, bias);
    lin.init(rng);
    M x = randomMat(rng, 5, 4), dx;
    ParamList<double> params;
    lin.addParams("lin", params);
    GradCheck gc([&] { return lin.forward(x); }, [&](const M& dy) { dx = lin.backward(dy); },
                 params);
    gc.run();
    gc.check("x", x, dx);
    gc.checkParams();
  }
}

TEST_CASE("LayerNorm gradients, affine and plain", "[nn][grad]") {
  for (bool affine : {true, false}) {
    Rng rng(2);
    LayerNorm<double> ln(6, affine);
    ParamList<double> params;
    ln.addParams("ln", params);
    randomize(params, rng);
    M x = randomMat(rng, 6, 3), dx;
    GradCheck gc([&] { return ln.forward(x); }, [&](const M& dy) { dx = ln.backward(dy); }, params);
    gc.run();
    gc.check("x", x, dx);
    gc.checkParams();
  }
}

TEST_CASE("GELU, SiLU and ReLU gradients", "[nn][grad]") {
  for (auto kind : {ActivationKind::Gelu, ActivationKind::Silu, ActivationKind::Relu}) {
    Rng rng(3);
    Activation<double> act(kind);
    M x = randomMat(rng, 4, 5, 3.0), dx;
    // ReLU has a kink at 0: keep the inputs away from it.
    for (Eigen::Index i = 0; i < x.size(); ++i)
      if (std::abs(x.data()[i]) < 0.1) x.data()[i] = 0.5;
    GradCheck gc([&] { return act.forward(x); }, [&](const M& dy) { dx = act.backward(dy); });
    gc.run();
    gc.check("x", x, dx);
  }
}

TEST_CASE("Dropout gradient with a fixed mask", "[nn][grad]") {
  Rng rng(4);
  Dropout<double> drop(0.3, 99);
  M x = randomMat(rng, 6, 6), dx;
  GradCheck gc(
      [&] {
        drop.reseed(99);  // the same mask on every evaluation
        return drop.forward(x, true);
      },
      [&](const M& dy) { dx = drop.backward(dy); });
  gc.run();
  gc.check("x", x, dx);
}

TEST_CASE("adaLN modulation and gate gradients", "[nn][grad]") {
  Rng rng(5);
  const Layout layout = Layout::fromLengths({2, 3});
  M x = randomMat(rng, 4, 5), scale = randomMat(rng, 4, 2), shift = randomMat(rng, 4, 2);
  for (double base : {1.0, 0.0}) {
    Modulation<double> mod(base);
    Modulation<double>::Grads g;
    const bool withShift = base == 1.0;
    GradCheck gc([&] { return mod.forward(x, scale, withShift ? shift : M(), layout); },
                 [&](const M& dy) { g = mod.backward(dy); });
    gc.run();
    gc.check("x", x, g.dx);
    gc.check("scale", scale, g.dscale);
    if (withShift) gc.check("shift", shift, g.dshift);
  }
}

TEST_CASE("MLP block gradients", "[nn][grad]") {
  Rng rng(6);
  Mlp<double> mlp(4, 8);
  mlp.init(rng);
  ParamList<double> params;
  mlp.addParams("mlp", params);
  M x = randomMat(rng, 4, 3), dx;
  GradCheck gc([&] { return mlp.forward(x); }, [&](const M& dy) { dx = mlp.backward(dy); }, params);
  gc.run();
  gc.check("x", x, dx);
  gc.checkParams();
}

TEST_CASE("Self-attention gradients over a ragged batch with a key mask", "[nn][grad]") {
  Rng rng(7);
  MultiHeadAttention<double> attn({8, 2, 0, true});
  attn.init(rng);
  ParamList<double> params;
  attn.addParams("attn", params);
  const Layout layout = Layout::fromLengths({3, 4});
  const KeyMask mask = {1, 1, 0, 1, 0, 1, 1};
  M x = randomMat(rng, 8, 7), dx;
  GradCheck gc([&] { return attn.forward(x, layout, mask); },
               [&](const M& dy) { dx = attn.backward(dy); }, params);
  gc.run();
  gc.check("x", x, dx);
  gc.checkParams();
}

TEST_CASE("Cross-attention gradients, context of another width, masked keys", "[nn][grad]") {
  Rng rng(8);
  MultiHeadAttention<double> attn({8, 4, 6, true});
  attn.init(rng);
  ParamList<double> params;
  attn.addParams("attn", params);
  const Layout lq = Layout::fromLengths({2, 3}), lk = Layout::fromLengths({4, 2});
  const KeyMask mask = {1, 0, 1, 1, 1, 1};
  M x = randomMat(rng, 8, 5), ctx = randomMat(rng, 6, 6), dx;
  GradCheck gc([&] { return attn.forward(x, lq, ctx, lk, mask); },
               [&](const M& dy) { dx = attn.backward(dy); }, params);
  gc.run();
  const M dctx = attn.contextGrad();
  gc.check("x", x, dx);
  gc.check("context", ctx, dctx);
  gc.checkParams();
}

TEST_CASE("Token and position embedding gradients", "[nn][grad]") {
  Rng rng(9);
  TokenEmbedding<double> tok(7, 4);
  PositionEmbedding<double> pos(5, 4);
  tok.init(rng, 1.0);
  pos.init(rng, 1.0);
  ParamList<double> params;
  tok.addParams("tok", params);
  pos.addParams("pos", params);
  const std::vector<int> ids = {3, 1, 3, 6, 0};
  const Layout layout = Layout::fromLengths({2, 3});
  GradCheck gc([&] { return pos.forward(tok.forward(ids), layout); },
               [&](const M& dy) { tok.backward(pos.backward(dy)); }, params);
  gc.run();
  gc.checkParams();
}

TEST_CASE("Sinusoidal step embedding gradient", "[nn][grad]") {
  std::vector<double> t = {0.0, 3.5, 17.0};
  std::vector<double> dt;
  GradCheck gc([&] { return sinusoidalEmbedding(t, 8, 100.0); },
               [&](const M& dy) { dt = sinusoidalEmbeddingBackward(t, dy, 100.0); });
  gc.run();
  gc.check("t", t.data(), dt.data(), Eigen::Index(t.size()));
}

TEST_CASE("Patch embedding gradients", "[nn][grad]") {
  Rng rng(10);
  PatchEmbedding<double> patch({2, 4, 6, 2, 3});
  patch.init(rng);
  ParamList<double> params;
  patch.addParams("patch_embed.proj", params);
  M images = randomMat(rng, 2 * 4 * 6, 2), dimg;
  GradCheck gc([&] { return patch.forward(images); },
               [&](const M& dy) { dimg = patch.backward(dy); }, params);
  gc.run();
  gc.check("images", images, dimg);
  gc.checkParams();
}

TEST_CASE("Concat, slice and mean-pool gradients", "[nn][grad]") {
  Rng rng(11);
  const Layout la = Layout::fromLengths({1, 2}), lb = Layout::fromLengths({3, 2});
  M a = randomMat(rng, 3, 3), b = randomMat(rng, 3, 5), da, db;
  Layout lc;
  GradCheck gc(
      [&] {
        const M c = concatTokens(a, la, b, lb, &lc);
        Layout ls;
        const M s = sliceTokens(c, lc, 1, 3, &ls);
        return M(meanPool(s, ls));
      },
      [&](const M& dy) {
        Layout ls = Layout::uniform(2, 2);
        const M ds = meanPoolBackward(dy, ls);
        concatTokensBackward(sliceTokensBackward(ds, lc, 1, 3), la, lb, da, db);
      });
  gc.run();
  gc.check("a", a, da);
  gc.check("b", b, db);
}

TEST_CASE("Cross-entropy and MSE gradients", "[nn][grad]") {
  Rng rng(12);
  M logits = randomMat(rng, 5, 4, 2.0), dl, pred = randomMat(rng, 3, 2),
    target = randomMat(rng, 3, 2), dp;
  const std::vector<int> targets = {4, -1, 0, 2};
  // Loss as a 1x1 "output" so that GradCheck's sum(R * y) is R times the loss.
  GradCheck ce([&] { return M::Constant(1, 1, softmaxCrossEntropy(logits, targets, (M*)nullptr)); },
               [&](const M& dy) {
                 softmaxCrossEntropy(logits, targets, &dl);
                 dl *= dy(0, 0);
               });
  ce.run();
  ce.check("logits", logits, dl);
  GradCheck mse([&] { return M::Constant(1, 1, mseLoss(pred, target, (M*)nullptr)); },
                [&](const M& dy) {
                  mseLoss(pred, target, &dp);
                  dp *= dy(0, 0);
                });
  mse.run();
  mse.check("pred", pred, dp);
}

TEST_CASE("Transformer encoder block gradients", "[nn][grad]") {
  Rng rng(13);
  TransformerBlock<double> block({8, 2, 16});
  block.init(rng);
  ParamList<double> params;
  block.addParams("blocks.0", params);
  randomize(params, rng);
  const Layout layout = Layout::fromLengths({3, 2});
  M x = randomMat(rng, 8, 5), dx;
  GradCheck gc([&] { return block.forward(x, layout); },
               [&](const M& dy) { dx = block.backward(dy); }, params);
  gc.run();
  gc.check("x", x, dx);
  gc.checkParams();
}

TEST_CASE("Whole DiT stack gradients: adaLN, cross- and self-attention, MLP, final layer",
          "[nn][grad]") {
  Rng rng(14);
  DiT<double>::Config c;
  c.dim = 8;
  c.heads = 2;
  c.blocks = 2;  // block 0 cross-attends, block 1 self-attends
  c.mlpHidden = 12;
  c.contextDim = 6;
  c.freqDim = 8;
  c.outDim = 3;
  DiT<double> dit(c);
  dit.init(rng, /*zeroModulation=*/false);  // adaLN-Zero would zero the gates and hide bugs
  ParamList<double> params = dit.params();
  randomize(params, rng);
  const Layout lx = Layout::fromLengths({3, 2}), lc = Layout::fromLengths({4, 3});
  const KeyMask mask = {1, 1, 0, 1, 1, 1, 1};
  const std::vector<double> steps = {2.0, 7.0};
  M x = randomMat(rng, 8, 5), ctx = randomMat(rng, 6, 7);
  DiT<double>::Grads g;
  GradCheck gc([&] { return dit.forward(x, lx, steps, ctx, lc, mask); },
               [&](const M& dy) { g = dit.backward(dy); }, params);
  gc.run();
  gc.check("x", x, g.dx);
  gc.check("context", ctx, g.dcontext);
  gc.checkParams();
}

TEST_CASE("LSTM gradients through time: inputs, start state, final state and every weight",
          "[nn][grad]") {
  Rng rng(21);
  Lstm<double> lstm(3, 4);
  lstm.init(rng);
  const int B = 2, L = 4;
  std::vector<M> xs;
  for (int t = 0; t < L; ++t) xs.push_back(randomMat(rng, 3, B));
  Lstm<double>::State start{randomMat(rng, 4, B, 0.5), randomMat(rng, 4, B, 0.5)};
  ParamList<double> params;
  lstm.addParams("lstm", params);
  // The output: every step's h, then the final c (so that dlast.c is exercised too).
  Lstm<double>::Grads g;
  const auto forward = [&] {
    const std::vector<M> hs = lstm.forward(xs, start);
    M y(4, B * (L + 1));
    for (int t = 0; t < L; ++t) y.middleCols(t * B, B) = hs[std::size_t(t)];
    // c of the last step, recomputed by stepping: forward() returns only the outputs.
    Lstm<double>::State s = start;
    for (const M& x : xs) lstm.step(x, s);
    y.rightCols(B) = s.c;
    return y;
  };
  const auto backward = [&](const M& dy) {
    std::vector<M> dhs;
    for (int t = 0; t < L; ++t) dhs.push_back(dy.middleCols(t * B, B));
    g = lstm.backward(dhs, {M::Zero(4, B), dy.rightCols(B)});
  };
  GradCheck gc(forward, backward, params);
  gc.run();
  for (int t = 0; t < L; ++t)
    gc.check("x" + std::to_string(t), xs[std::size_t(t)], g.dxs[std::size_t(t)]);
  gc.check("h0", start.h, g.dstart.h);
  gc.check("c0", start.c, g.dstart.c);
  gc.checkParams();
}

TEST_CASE("LSTM: step() is forward() one step at a time, with PyTorch's names and shapes", "[nn]") {
  Rng rng(3);
  Lstm<float> lstm(5, 6);
  lstm.init(rng);
  std::vector<Mat<float>> xs;
  for (int t = 0; t < 3; ++t) xs.push_back(Mat<float>::Random(5, 2));
  const auto hs = lstm.forward(xs, lstm.zeroState(2));
  auto s = lstm.zeroState(2);
  for (int t = 0; t < 3; ++t) {
    lstm.step(xs[std::size_t(t)], s);
    CHECK((s.h - hs[std::size_t(t)]).cwiseAbs().maxCoeff() == 0.0f);
  }
  ParamList<float> params;
  lstm.addParams("enc", params);
  REQUIRE(params.size() == 4);
  CHECK(params[0].name == "enc.weight_ih");
  CHECK(params[0].param->shape == std::vector<std::int64_t>{24, 5});
  CHECK(params[1].param->shape == std::vector<std::int64_t>{24, 6});
  CHECK(params[3].name == "enc.bias_hh");
  CHECK_THROWS_AS(lstm.forward({Mat<float>::Zero(4, 2)}, lstm.zeroState(2)), std::invalid_argument);
}
