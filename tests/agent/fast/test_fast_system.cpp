// The fast system's inference call: K DDIM passes through nn::DiTInference equal the same
// loop over the training forward pass; seeded, deterministic; its sizes and errors.
#include <catch2/catch.hpp>

#include "agent/fast/diffusion.h"
#include "agent/fast/fast_system.h"
#include "core/error.h"
#include "fast_test_util.h"

using namespace fsd::agent::fast;
using fsd::nn::Layout;
using fsd::nn::Rng;
using fsd::sim::Action;

namespace {

using fsd::agent::fast::test::randomNet;
using fsd::agent::fast::test::seededMat;

// The DDIM loop of FastInference::sample, written over FastSystem::forward.
Mat<float> referenceSample(FastSystem<float>& net, const Normalization& norm,
                           const StateVector& state, const std::vector<Action>& previous,
                           const Mat<float>& vl, std::uint64_t seed) {
  const Config& c = net.config();
  Mat<float> s(kStateDim, 1), h(5, c.history), x(kActionDim, c.horizon);
  norm.state.normalize(state.data(), s.data());
  historyInputs<float>(previous, c.history, norm.action, h);
  Rng rng(seed);
  gaussianNoise(rng, x.data(), int(x.size()));
  const auto steps = samplingSteps(c.diffusion.train_steps, c.diffusion.sample_steps);
  Mat<float> x0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    x0 = net.forward(s, h, x, {float(steps[k])}, vl, Layout::uniform(1, int(vl.cols())));
    for (int i = 0; i < kActionDim; ++i) {
      const auto u = std::size_t(i);
      const float lo = float((norm.action.low[u] - norm.action.mean[u]) / norm.action.std[u]);
      const float hi = float((norm.action.high[u] - norm.action.mean[u]) / norm.action.std[u]);
      x0.row(i) = x0.row(i).cwiseMax(lo).cwiseMin(hi);
    }
    if (k + 1 < steps.size())
      ddimStep(x.data(), x0.data(), alphaBar(steps[k], c.diffusion.train_steps),
               alphaBar(steps[k + 1], c.diffusion.train_steps), int(x.size()));
  }
  return x0;
}

}  // namespace

TEST_CASE("FastInference::sample equals the DDIM loop over the training forward pass",
          "[fast][infer]") {
  for (int horizon : {1, 2, 4})
    for (int K : {1, 4}) {
      Config c = test::tinyConfig();
      c.dim = 32;
      c.heads = 4;
      c.mlp_hidden = 48;
      c.blocks = 4;
      c.horizon = horizon;
      c.diffusion.train_steps = 1000;
      c.diffusion.sample_steps = K;
      FastSystem<float> net = randomNet(c, 24, 40 + horizon);
      const Normalization norm = defaultNormalization();
      FastInference infer(net, norm);
      const Mat<float> vl = seededMat(7, 24, 8);
      infer.setContext(vl, 3);
      REQUIRE(infer.contextVersion() == 3);
      const StateVector state = {30, -4, 6, 0.5, 0.866, 26, 2, 12, 9};
      const std::vector<Action> previous = {Action::Ascend, Action::Forward9, Action::TurnLeft};
      const auto chunk = infer.sample(state, previous, 99);
      const Mat<float> ref = referenceSample(net, norm, state, previous, vl, 99);
      INFO("H " << horizon << " K " << K);
      REQUIRE(chunk.normalized.cols() == horizon);
      REQUIRE((chunk.normalized - ref).cwiseAbs().maxCoeff() < 1e-4f);
      REQUIRE(int(chunk.actions.size()) == horizon);
      for (int h = 0; h < horizon; ++h)
        REQUIRE(decodeAction(chunk.vectors[std::size_t(h)]) == chunk.actions[std::size_t(h)]);
    }
}

TEST_CASE("Sampling is seeded: the same seed gives the same bytes", "[fast][infer]") {
  const Config c = test::tinyConfig();
  FastSystem<float> net = randomNet(c, 6, 5);
  FastInference a(net, defaultNormalization()), b(net, defaultNormalization());
  const Mat<float> vl = seededMat(8, 6, 3);
  a.setContext(vl);
  b.setContext(vl);
  const StateVector state = {10, 0, 3, 0, 1, 13, 0, 10, 2};
  const auto first = a.sample(state, {Action::Ascend}, 1234);
  a.sample(state, {Action::Ascend, Action::TurnLeft}, 77);  // nothing carries over
  const auto again = a.sample(state, {Action::Ascend}, 1234);
  const auto other = b.sample(state, {Action::Ascend}, 1234);
  REQUIRE(std::memcmp(first.normalized.data(), again.normalized.data(), sizeof(float) * 2 * 4) ==
          0);
  REQUIRE(std::memcmp(first.normalized.data(), other.normalized.data(), sizeof(float) * 2 * 4) ==
          0);
  REQUIRE(first.normalized != a.sample(state, {Action::Ascend}, 1235).normalized);
}

TEST_CASE("The history input: the last N actions, most recent first, zeros before the start",
          "[fast]") {
  const Normalizer n = defaultNormalization().action;
  Mat<float> h(5, 3);
  historyInputs<float>({Action::Ascend, Action::Forward9, Action::TurnLeft, Action::Forward3}, 3, n,
                       h);
  float z[kActionDim], f[kActionDim];
  const ActionVector left = encodeAction(Action::TurnLeft), f3 = encodeAction(Action::Forward3);
  n.normalize(left.data(), z);
  n.normalize(f3.data(), f);
  REQUIRE(h(0, 0) == f[0]);  // slot 0: the most recent, forward_3
  REQUIRE(h(1, 1) == z[1]);  // slot 1: the turn before it
  REQUIRE(h(4, 2) == 1);     // slot 2: forward_9; ascend falls off
  REQUIRE(h(0, 2) > h(0, 0));
  historyInputs<float>({Action::TurnLeft}, 3, n, h);
  REQUIRE(h(1, 0) == z[1]);
  REQUIRE(h.col(1).isZero());
  REQUIRE(h.col(2).isZero());
}

TEST_CASE("Fast system sizes and impossible configs", "[fast]") {
  FastSystem<float> net(Config{}, 128);
  fsd::nn::ParamList<float> params;
  net.addParams("fast", params);
  REQUIRE(fsd::nn::findParam(params, "fast.dit.blocks.3.attn.q.weight") != nullptr);
  REQUIRE(fsd::nn::findParam(params, "fast.dit.blocks.0.attn.k.weight")->shape ==
          std::vector<std::int64_t>{128, 128});
  REQUIRE(fsd::nn::findParam(params, "fast.sed.fc1.weight")->shape ==
          std::vector<std::int64_t>{128, kStateDim});
  REQUIRE(fsd::nn::findParam(params, "fast.aed.action.fc1.weight")->shape ==
          std::vector<std::int64_t>{128, kActionDim + 32});
  REQUIRE(fsd::nn::findParam(params, "fast.aed.history_pos.weight")->shape ==
          std::vector<std::int64_t>{8, 128});
  REQUIRE(fsd::nn::findParam(params, "fast.add.fc2.weight")->shape ==
          std::vector<std::int64_t>{kActionDim, 128});
  INFO("fast parameters " << fsd::nn::countParams(params));
  REQUIRE(fsd::nn::countParams(params) < 1200000);

  Config bad;
  bad.horizon = 3;
  REQUIRE_THROWS_WITH(FastSystem<float>(bad, 128),
                      "fast system: horizon: expected 1, 2 or 4, got 3");
  bad = Config{};
  bad.diffusion.sample_steps = 20;
  bad.diffusion.train_steps = 10;
  REQUIRE_THROWS_WITH(
      FastSystem<float>(bad, 128),
      "fast system: diffusion/sample_steps: expected at most train_steps (10), got 20");
  bad = Config{};
  bad.dim = 100;
  bad.heads = 8;
  REQUIRE_THROWS_AS(FastSystem<float>(bad, 128), fsd::Error);
  REQUIRE_THROWS_WITH(FastSystem<float>(Config{}, 0), Catch::Contains("context width 0"));
  FastInference infer(net, defaultNormalization());
  REQUIRE_THROWS_AS(infer.sample({}, {}, 1), std::logic_error);
}

TEST_CASE(
    "Sampling in passes: begin + K passes + finish is sample(), and a context changed "
    "between passes serves the rest",
    "[fast][infer]") {
  const Config c = test::tinyConfig();
  FastSystem<float> net = randomNet(c, 6, 5);
  FastInference a(net, defaultNormalization()), b(net, defaultNormalization());
  const Mat<float> vl = seededMat(8, 6, 3), vl2 = seededMat(8, 6, 4);
  const StateVector state = {10, 0, 3, 0, 1, 13, 0, 10, 2};
  a.setContext(vl);
  b.setContext(vl);
  const auto whole = a.sample(state, {Action::Ascend}, 99);
  b.begin(state, {Action::Ascend}, 99);
  CHECK_THROWS_AS(b.finish(), std::logic_error);
  const int K = b.passesLeft();
  REQUIRE(K == int(a.steps().size()));
  while (b.passesLeft() > 0) b.pass();
  CHECK_THROWS_AS(b.pass(), std::logic_error);
  const auto pieces = b.finish();
  REQUIRE(std::memcmp(whole.normalized.data(), pieces.normalized.data(),
                      sizeof(float) * std::size_t(whole.normalized.size())) == 0);
  // A new VL_sf before the last pass changes the result; the same one again does not.
  b.begin(state, {Action::Ascend}, 99);
  for (int k = 0; k < K - 1; ++k) b.pass();
  b.setContext(vl2, 2);
  b.pass();
  CHECK(b.finish().normalized != whole.normalized);
  CHECK(b.contextVersion() == 2);
}
