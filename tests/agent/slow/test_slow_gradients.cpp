// The slow system's backward passes against finite differences (tests/agent/nn/grad_check.h):
// the fusion block, and the whole system (text encoder, patches, queries, fusion, the shared
// text of several frames) on a tiny config.
#include <catch2/catch.hpp>

#include "../nn/grad_check.h"
#include "slow_test_util.h"

using namespace fsd::agent::slow;
using fsd::nn::Layout;
using fsd::nn::ParamList;
using fsd::nn::Rng;
using fsd::nn::test::GradCheck;
using fsd::nn::test::M;
using fsd::nn::test::randomize;
using fsd::nn::test::randomMat;

TEST_CASE("Fusion block gradients: self-attention, cross-attention to the text, MLP",
          "[slow][grad]") {
  Rng rng(21);
  FusionBlock<double> block(8, 2, 12);
  block.init(rng);
  ParamList<double> params;
  block.addParams("fusion_blocks.0", params);
  randomize(params, rng);
  const Layout lx = Layout::fromLengths({3, 4}), lt = Layout::fromLengths({5, 2});
  M x = randomMat(rng, 8, 7), text = randomMat(rng, 8, 7);
  FusionBlock<double>::Grads g;
  GradCheck gc([&] { return block.forward(x, lx, text, lt); },
               [&](const M& dy) { g = block.backward(dy); }, params);
  gc.run();
  gc.check("x", x, g.dx);
  gc.check("text", text, g.dtext);
  gc.checkParams();
}

TEST_CASE("Whole slow system gradients, two instructions shared by three frames", "[slow][grad]") {
  const Config c = test::tinyConfig();
  SlowSystem<double> slow(c, 7);
  Rng rng(22);
  slow.init(rng);
  ParamList<double> params;
  slow.addParams("slow", params);
  randomize(params, rng);
  const std::vector<std::vector<int>> texts = {{2, 5, 6, 3}, {2, 1, 4, 4, 6, 3}};
  const std::vector<int> textOf = {0, 1, 0};
  M images(3 * 8 * 8, 3);
  for (int f = 0; f < 3; ++f)
    images.col(f) = imageColumn<double>(test::randomFrame(30 + f, 8).view(), 8);
  M dimages;
  GradCheck gc([&] { return slow.forward(texts, images, textOf); },
               [&](const M& dy) { dimages = slow.backward(dy); }, params);
  gc.run();
  gc.check("images", images, dimages);
  gc.checkParams();
}
