// LoRA adapters: gradients, training only the adapters, merging.
#include <catch2/catch.hpp>

#include "agent/nn/nn.h"
#include "grad_check.h"

using namespace fsd::nn;
using fsd::nn::test::GradCheck;
using fsd::nn::test::M;
using fsd::nn::test::randomMat;

TEST_CASE("LoRA-wrapped Linear gradients, base trainable and frozen", "[nn][lora][grad]") {
  for (bool frozenBase : {false, true}) {
    Rng rng(1);
    Linear<double> lin(6, 4);
    lin.init(rng);
    lin.enableLora(2, 16, rng);
    lin.loraB.value = RMat<double>::Random(4, 2);  // B starts at zero; make the check see A
    ParamList<double> params;
    lin.addParams("q", params);
    REQUIRE(params.size() == 4);
    REQUIRE(params[2].name == "q.lora_A.weight");
    REQUIRE(params[2].param->shape == std::vector<std::int64_t>{2, 6});
    REQUIRE(params[3].param->shape == std::vector<std::int64_t>{4, 2});
    if (frozenBase) REQUIRE(freezeAllButLora(params) == 2);
    M x = randomMat(rng, 6, 3), dx;
    GradCheck gc([&] { return lin.forward(x); }, [&](const M& dy) { dx = lin.backward(dy); },
                 params);
    gc.run();
    gc.check("x", x, dx);
    gc.checkParams();
    if (frozenBase) REQUIRE(lin.weight.grad.isZero());
  }
}

TEST_CASE("A new adapter leaves outputs unchanged and merged equals unmerged", "[nn][lora]") {
  Rng rng(2);
  DiT<float>::Config c;
  c.dim = 32;
  c.heads = 4;
  c.blocks = 2;
  c.mlpHidden = 64;
  c.freqDim = 16;
  c.outDim = 3;
  DiT<float> dit(c);
  dit.init(rng, false);
  const Layout lx = Layout::uniform(2, 3), lc = Layout::uniform(2, 5);
  const Mat<float> x = Mat<float>::Random(32, 6), ctx = Mat<float>::Random(32, 10);
  const std::vector<float> steps = {1, 3};
  const Mat<float> base = dit.forward(x, lx, steps, ctx, lc);
  LoraConfig lc8;
  lc8.rank = 4;
  REQUIRE(addLora(dit.linears(), lc8, rng) == 8);  // q, k, v, o of two blocks
  REQUIRE(dit.forward(x, lx, steps, ctx, lc) == base);
  ParamList<float> params = dit.params();
  REQUIRE(freezeAllButLora(params) == 16);
  for (const auto& p : params)
    if (p.name.find("lora_B") != std::string::npos) p.param->value.setRandom();
  const Mat<float> adapted = dit.forward(x, lx, steps, ctx, lc);
  REQUIRE((adapted - base).cwiseAbs().maxCoeff() > 1e-3f);
  mergeLora(dit.linears());
  REQUIRE(dit.params().size() == params.size() - 16);
  const Mat<float> merged = dit.forward(x, lx, steps, ctx, lc);
  REQUIRE((merged - adapted).cwiseAbs().maxCoeff() < 1e-4f);
}

TEST_CASE("Training with the base frozen changes only the adapters", "[nn][lora]") {
  Rng rng(3);
  Linear<float> lin(8, 8);
  lin.init(rng);
  const RMat<float> w0 = lin.weight.value, b0 = lin.bias.value;
  lin.enableLora(2, 16, rng);
  ParamList<float> params;
  lin.addParams("fc", params);
  freezeAllButLora(params);
  AdamW<float> opt(params, {});
  const Mat<float> x = Mat<float>::Random(8, 16), target = Mat<float>::Random(8, 16);
  double first = 0, last = 0;
  for (int i = 0; i < 200; ++i) {
    zeroGrad(params);
    Mat<float> d;
    const double loss = mseLoss(lin.forward(x), target, &d);
    if (i == 0) first = loss;
    last = loss;
    lin.backward(d);
    opt.step(1e-2);
  }
  REQUIRE(last < first * 0.9);
  REQUIRE(lin.weight.value == w0);
  REQUIRE(lin.bias.value == b0);
}
