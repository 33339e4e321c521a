// The whole agent's backward pass against finite differences on a tiny config: VL_sf flows
// from the slow system into the fast system's cross-attention, so every parameter of both
// systems gets its gradient through one loss.
#include <catch2/catch.hpp>
#include <limits>

#include "../nn/grad_check.h"
#include "agent/model/fsd_net.h"
#include "model_test_util.h"

using namespace fsd::agent::model;
using fsd::nn::Rng;
using fsd::nn::test::GradCheck;
using fsd::nn::test::M;
using fsd::nn::test::randomize;
using fsd::nn::test::randomMat;

TEST_CASE("Whole agent gradients: slow system -> VL_sf -> fast system", "[model][grad]") {
  const Config c = test::tinyConfig();
  FsdNet<double> net(c, 9);
  // Ids 5 and 6 are numbers, so that num_embed is reached too.
  const double n = std::numeric_limits<double>::quiet_NaN();
  net.slow.setTokenValues({n, n, n, n, n, 20, 135, n, n});
  Rng rng(51);
  net.init(rng, /*zeroModulation=*/false);
  const auto params = net.params();
  randomize(params, rng);
  FsdNet<double>::Batch b;
  b.texts = {{2, 5, 7, 3}, {2, 8, 1, 6, 3}};
  b.textOf = {1, 0, 1};
  const int F = 3;
  b.images = randomMat(rng, 3 * 8 * 8, F);
  b.states = randomMat(rng, fsd::agent::fast::kStateDim, F);
  b.history = randomMat(rng, 5, c.fast.history * F);
  b.noisy = randomMat(rng, fsd::agent::fast::kActionDim, c.fast.horizon * F);
  b.steps = {3.0, 11.0, 19.0};
  GradCheck gc([&] { return net.forward(b); }, [&](const M& dy) { net.backward(dy); }, params);
  gc.run();
  gc.checkParams();
  fsd::nn::test::requireEveryGradientButKeyBiases(params);
}
