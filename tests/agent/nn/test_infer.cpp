// The inference path computes what the training path computes, without allocating.
#include <catch2/catch.hpp>
#include <cstdlib>

#include "agent/nn/nn.h"

using namespace fsd::nn;

// Counts heap allocations while armed: Eigen and operator new both end in malloc.
namespace {
bool gCounting = false;
long gAllocations = 0;
}  // namespace
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* malloc(std::size_t n) noexcept {
  if (gCounting) ++gAllocations;
  return __libc_malloc(n);
}

namespace {

DiT<float>::Config smallConfig(bool crossFirst, int outDim) {
  DiT<float>::Config c;
  c.dim = 64;
  c.heads = 4;
  c.blocks = 4;
  c.mlpHidden = 128;
  c.contextDim = 48;
  c.freqDim = 32;
  c.outDim = outDim;
  c.crossFirst = crossFirst;
  return c;
}

}  // namespace

TEST_CASE("DiT inference matches the training forward pass", "[nn][infer]") {
  for (bool crossFirst : {true, false})
    for (int outDim : {0, 5}) {
      DiT<float> dit(smallConfig(crossFirst, outDim));
      Rng rng(7);
      dit.init(rng, false);
      const std::vector<float> steps = {30, 20, 10, 0};
      DiTInference infer(dit, steps);
      const Mat<float> tokens = Mat<float>::Random(64, 6), ctx = Mat<float>::Random(48, 19);
      KeyMask mask(19, 1);
      mask[3] = mask[11] = 0;
      infer.setContext(ctx, mask);
      for (int k = 0; k < 4; ++k)
        for (int outBegin : {0, 5}) {
          const Mat<float> ref = dit.forward(tokens, Layout::uniform(1, 6), {steps[std::size_t(k)]},
                                             ctx, Layout::uniform(1, 19), mask);
          Mat<float> out(infer.outDim(), 6 - outBegin);
          infer.run(k, tokens, outBegin, out);
          INFO("crossFirst " << crossFirst << " outDim " << outDim << " k " << k << " outBegin "
                             << outBegin);
          REQUIRE((out - ref.rightCols(6 - outBegin)).cwiseAbs().maxCoeff() <
                  1e-4f * std::max(1.0f, ref.cwiseAbs().maxCoeff()));
        }
    }
}

TEST_CASE("DiT inference allocates nothing per pass or per context", "[nn][infer]") {
  DiT<float> dit(smallConfig(true, 4));
  Rng rng(8);
  dit.init(rng, false);
  DiTInference infer(dit, {3, 2, 1, 0});
  const Mat<float> tokens = Mat<float>::Random(64, 6), ctx = Mat<float>::Random(48, 40);
  Mat<float> out(4, 1);
  infer.setContext(ctx);
  infer.run(0, tokens, 5, out);  // first use
  gCounting = true;
  gAllocations = 0;
  infer.setContext(ctx);
  for (int k = 0; k < 4; ++k) infer.run(k, tokens, 5, out);
  gCounting = false;
  REQUIRE(gAllocations == 0);
}

TEST_CASE("DiT inference refuses unmerged LoRA adapters", "[nn][infer]") {
  DiT<float> dit(smallConfig(true, 4));
  Rng rng(9);
  dit.init(rng);
  addLora(dit.linears(), LoraConfig{}, rng);
  REQUIRE_THROWS_WITH(DiTInference(dit, {1}), Catch::Contains("merge the LoRA adapters"));
  mergeLora(dit.linears());
  REQUIRE_NOTHROW(DiTInference(dit, {1}));
}

TEST_CASE("bf16 inference stays within 2 percent of the float path", "[nn][infer]") {
  DiT<float> dit(smallConfig(true, 5));
  Rng rng(10);
  dit.init(rng, false);
  DiTInference::Config fc, bc;
  bc.bf16 = true;
  DiTInference f32(dit, {30, 20, 10, 0}, fc), bf16(dit, {30, 20, 10, 0}, bc);
  const Mat<float> tokens = Mat<float>::Random(64, 6), ctx = Mat<float>::Random(48, 30);
  f32.setContext(ctx);
  bf16.setContext(ctx);
  for (int k = 0; k < 4; ++k) {
    Mat<float> a(5, 6), b(5, 6);
    f32.run(k, tokens, 0, a);
    bf16.run(k, tokens, 0, b);
    const float err = (a - b).cwiseAbs().maxCoeff() / a.cwiseAbs().maxCoeff();
    INFO("pass " << k << ": max error relative to the largest output " << err);
    REQUIRE(err < 0.02f);
    REQUIRE(err > 0.0f);  // it is reduced precision
  }
}
