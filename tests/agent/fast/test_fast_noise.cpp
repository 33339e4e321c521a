// The fast system's inference from a given initial noise x^K: a seeded call is exactly the call
// on the noise the seed draws, which is what lets the Python twin (python/examples/fsd_torch.py)
// be checked against the C++ on the same noise.
#include <catch2/catch.hpp>
#include <cstring>

#include "agent/fast/diffusion.h"
#include "agent/fast/fast_system.h"
#include "core/error.h"
#include "fast_test_util.h"

using namespace fsd::agent::fast;
using fsd::nn::Rng;
using fsd::sim::Action;

namespace {

using fsd::agent::fast::test::randomNet;
using fsd::agent::fast::test::seededMat;

bool sameBytes(const Mat<float>& a, const Mat<float>& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(float) * std::size_t(a.size())) == 0;
}

}  // namespace

TEST_CASE("A seeded sample equals the sample on the noise its seed draws", "[fast][infer]") {
  for (int horizon : {1, 2, 4})
    for (int K : {1, 4}) {
      Config c = test::tinyConfig();
      c.horizon = horizon;
      c.diffusion.train_steps = 1000;
      c.diffusion.sample_steps = K;
      FastSystem<float> net = randomNet(c, 6, 11 + horizon);
      FastInference seeded(net, defaultNormalization()), given(net, defaultNormalization());
      const Mat<float> vl = seededMat(3, 6, 5);
      seeded.setContext(vl);
      given.setContext(vl);
      const StateVector state = {40, 5, -2, 0.5, 0.866, 22, 1, 30, 7};
      const std::vector<Action> previous = {Action::TurnLeft, Action::Forward6};
      for (std::uint64_t seed : {0ull, 1ull, 987654321ull}) {
        INFO("H " << horizon << " K " << K << " seed " << seed);
        // The noise as the seeded path has always drawn it: Rng(seed), column by column.
        Mat<float> noise(kActionDim, horizon);
        Rng rng(seed);
        gaussianNoise(rng, noise.data(), int(noise.size()));
        REQUIRE(sameBytes(seeded.seededNoise(seed), noise));
        REQUIRE(sameBytes(fsd::agent::fast::seededNoise(seed, horizon), noise));
        const auto a = seeded.sample(state, previous, seed);
        const auto b = given.sample(state, previous, noise);
        REQUIRE(sameBytes(a.normalized, b.normalized));
        REQUIRE(a.actions == b.actions);
        for (int h = 0; h < horizon; ++h)
          REQUIRE(a.vectors[std::size_t(h)] == b.vectors[std::size_t(h)]);
      }
    }
}

TEST_CASE("Sampling in passes from a given noise equals sample() on it", "[fast][infer]") {
  const Config c = test::tinyConfig();
  FastSystem<float> net = randomNet(c, 6, 5);
  FastInference a(net, defaultNormalization()), b(net, defaultNormalization());
  const Mat<float> vl = seededMat(8, 6, 3);
  a.setContext(vl);
  b.setContext(vl);
  const StateVector state = {10, 0, 3, 0, 1, 13, 0, 10, 2};
  const Mat<float> noise = seededMat(21, kActionDim, c.horizon) * 2.0f;
  const auto whole = a.sample(state, {}, noise);
  b.begin(state, {}, noise);
  while (b.passesLeft() > 0) b.pass();
  REQUIRE(sameBytes(whole.normalized, b.finish().normalized));
  // The noise is the call's only randomness: other noise, another chunk.
  const Mat<float> other = seededMat(22, kActionDim, c.horizon) * 2.0f;
  REQUIRE(a.sample(state, {}, other).normalized != whole.normalized);
}

TEST_CASE("Initial noise of the wrong shape is an fsd::Error naming both shapes", "[fast]") {
  const Config c = test::tinyConfig();  // H = 2
  FastSystem<float> net = randomNet(c, 6, 5);
  FastInference infer(net, defaultNormalization());
  infer.setContext(seededMat(8, 6, 3));
  const StateVector state = {10, 0, 3, 0, 1, 13, 0, 10, 2};
  REQUIRE_THROWS_WITH(
      infer.sample(state, {}, Mat<float>::Zero(kActionDim, 3)),
      "fast system: initial noise of 4 x 3; expected 4 x 2 (action dims x horizon)");
  REQUIRE_THROWS_AS(infer.begin(state, {}, Mat<float>::Zero(2, kActionDim)), fsd::Error);
  // A refused begin starts no call.
  REQUIRE_THROWS_AS(infer.pass(), std::logic_error);
}
