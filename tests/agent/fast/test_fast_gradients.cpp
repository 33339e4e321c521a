// The fast system's backward passes against finite differences (tests/agent/nn/grad_check.h):
// SED, AED (chunk and history), ADD, and the whole system with its DiT and VL_sf context.
#include <catch2/catch.hpp>

#include "../nn/grad_check.h"
#include "agent/fast/actions.h"
#include "agent/fast/fast_system.h"
#include "agent/fast/state.h"
#include "fast_test_util.h"

using namespace fsd::agent::fast;
using fsd::nn::Layout;
using fsd::nn::ParamList;
using fsd::nn::Rng;
using fsd::nn::test::GradCheck;
using fsd::nn::test::M;
using fsd::nn::test::randomize;
using fsd::nn::test::randomMat;

TEST_CASE("SED gradients", "[fast][grad]") {
  Rng rng(31);
  StateEncoder<double> sed(8);
  sed.init(rng);
  ParamList<double> params;
  sed.addParams("sed", params);
  M x = randomMat(rng, kStateDim, 3), dx;
  GradCheck gc([&] { return sed.forward(x); }, [&](const M& dy) { dx = sed.backward(dy); }, params);
  gc.run();
  gc.check("states", x, dx);
  gc.checkParams();
}

TEST_CASE("AED gradients: noisy chunk with its step embedding, and the history", "[fast][grad]") {
  Rng rng(32);
  ActionEncoder<double> aed(8, 3, 2);
  aed.init(rng);
  ParamList<double> params;
  aed.addParams("aed", params);
  randomize(params, rng);
  const std::vector<double> steps = {3.0, 8.0};
  M noisy = randomMat(rng, kActionDim, 4), history = randomMat(rng, 5, 6), dn, dh;
  GradCheck chunk([&] { return aed.forwardChunk(noisy, steps); },
                  [&](const M& dy) { dn = aed.backwardChunk(dy); }, params);
  chunk.run();
  chunk.check("noisy", noisy, dn);
  chunk.checkParams();
  GradCheck past([&] { return aed.forwardHistory(history); },
                 [&](const M& dy) { dh = aed.backwardHistory(dy); }, params);
  past.run();
  past.check("history", history, dh);
  past.checkParams();
}

TEST_CASE("ADD gradients", "[fast][grad]") {
  Rng rng(33);
  ActionDecoder<double> add(8);
  add.init(rng);
  ParamList<double> params;
  add.addParams("add", params);
  M x = randomMat(rng, 8, 5), dx;
  GradCheck gc([&] { return add.forward(x); }, [&](const M& dy) { dx = add.backward(dy); }, params);
  gc.run();
  gc.check("tokens", x, dx);
  gc.checkParams();
}

TEST_CASE("Whole fast system gradients: SED, AED, DiT on VL_sf, ADD", "[fast][grad]") {
  const Config c = test::tinyConfig();
  FastSystem<double> fast(c, 6);
  Rng rng(34);
  fast.init(rng, /*zeroModulation=*/false);  // adaLN-Zero would zero the gates and hide bugs
  ParamList<double> params;
  fast.addParams("fast", params);
  randomize(params, rng);
  const int B = 2;
  M states = randomMat(rng, kStateDim, B), history = randomMat(rng, 5, c.history * B);
  M noisy = randomMat(rng, kActionDim, c.horizon * B), context = randomMat(rng, 6, 7);
  const Layout lc = Layout::fromLengths({3, 4});
  const std::vector<double> steps = {2.0, 9.0};
  FastSystem<double>::Grads g;
  GradCheck gc([&] { return fast.forward(states, history, noisy, steps, context, lc); },
               [&](const M& dy) { g = fast.backward(dy); }, params);
  gc.run();
  gc.check("states", states, g.dstates);
  gc.check("history", history, g.dhistory);
  gc.check("noisy", noisy, g.dnoisy);
  gc.check("context", context, g.dcontext);
  gc.checkParams();
}
