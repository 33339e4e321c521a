// The noise schedule, the DDIM steps and the seeded noise.
#include <catch2/catch.hpp>

#include "agent/fast/diffusion.h"

using namespace fsd::agent::fast;

TEST_CASE("Cosine schedule: nearly clean at step 0, pure noise at T - 1, decreasing",
          "[fast][diffusion]") {
  REQUIRE(alphaBar(0, 1000) > 0.9999);
  REQUIRE(alphaBar(0, 1000) < 1.0);
  REQUIRE(alphaBar(999, 1000) == 0.0);
  for (int k = 1; k < 1000; ++k) REQUIRE(alphaBar(k, 1000) < alphaBar(k - 1, 1000));
  REQUIRE(alphaBar(499, 1000) == Approx(0.5).margin(0.02));
  REQUIRE_THROWS(alphaBar(1000, 1000));
}

TEST_CASE("DDIM visits K of the T steps, the noisiest first", "[fast][diffusion]") {
  REQUIRE(samplingSteps(1000, 4) == std::vector<int>{999, 749, 499, 249});
  REQUIRE(samplingSteps(1000, 1) == std::vector<int>{999});
  REQUIRE(samplingSteps(10, 10) == std::vector<int>{9, 8, 7, 6, 5, 4, 3, 2, 1, 0});
  REQUIRE_THROWS(samplingSteps(10, 11));
}

TEST_CASE("Noising and a DDIM step with a perfect clean prediction", "[fast][diffusion]") {
  const double clean[3] = {1.0, -2.0, 0.5}, noise[3] = {0.3, 0.1, -1.2};
  double x[3];
  const double a = alphaBar(749, 1000), b = alphaBar(499, 1000);
  addNoise(clean, noise, a, 3, x);
  REQUIRE(x[1] == Approx(std::sqrt(a) * -2.0 + std::sqrt(1 - a) * 0.1));
  // Knowing the clean chunk, a DDIM step lands where noising with the same eps would.
  ddimStep(x, clean, a, b, 3);
  double expected[3];
  addNoise(clean, noise, b, 3, expected);
  for (int i = 0; i < 3; ++i) REQUIRE(x[i] == Approx(expected[i]));
}

TEST_CASE("Seeded noise: the same seed gives the same values", "[fast][diffusion]") {
  float a[7], b[7], c[7];
  fsd::Rng r1(5), r2(5), r3(6);
  gaussianNoise(r1, a, 7);
  gaussianNoise(r2, b, 7);
  gaussianNoise(r3, c, 7);
  REQUIRE(std::equal(a, a + 7, b));
  REQUIRE_FALSE(std::equal(a, a + 7, c));
}
