// AdamW, clipping and the learning-rate schedule.
#include <catch2/catch.hpp>

#include "agent/nn/nn.h"

using namespace fsd::nn;

TEST_CASE("AdamW minimises a quadratic and skips frozen parameters", "[nn][optim]") {
  Parameter<double> a, b;
  a.resize({3});
  b.resize({2});
  a.value << 1, -2, 3;
  b.value << 5, 5;
  b.frozen = true;
  ParamList<double> params = {{"a", &a}, {"b", &b}};
  AdamW<double> opt(params, {0.05, 0.9, 0.999, 1e-8, 0.0});
  for (int i = 0; i < 500; ++i) {
    a.grad = 2 * a.value;  // d/da |a|^2
    b.grad.setOnes();
    opt.step();
  }
  REQUIRE(a.value.cwiseAbs().maxCoeff() < 1e-2);
  REQUIRE(b.value(0) == 5);
}

TEST_CASE("AdamW weight decay is decoupled from the gradient", "[nn][optim]") {
  Parameter<double> p;
  p.resize({1});
  p.value(0) = 2.0;
  AdamW<double> opt({{"p", &p}}, {0.1, 0.9, 0.999, 1e-8, 0.5});
  opt.step();  // zero gradient: only the decay acts
  REQUIRE(p.value(0) == Approx(2.0 * (1 - 0.1 * 0.5)));
  REQUIRE(AdamW<double>::Config{}.weightDecay == 1e-5);
}

TEST_CASE("Gradient-norm clipping scales to the limit and reports the norm", "[nn][optim]") {
  Parameter<double> a, b;
  a.resize({1});
  b.resize({1});
  a.grad(0) = 3;
  b.grad(0) = 4;
  const ParamList<double> params = {{"a", &a}, {"b", &b}};
  REQUIRE(clipGradNorm(params, 1.0) == Approx(5.0));
  REQUIRE(a.grad(0) == Approx(0.6));
  REQUIRE(b.grad(0) == Approx(0.8));
  REQUIRE(clipGradNorm(params, 10.0) == Approx(1.0));
  REQUIRE(a.grad(0) == Approx(0.6));
}

TEST_CASE("Warm-up then cosine decay", "[nn][optim]") {
  REQUIRE(warmupCosineLr(0, 10, 110, 1.0) == Approx(0.1));
  REQUIRE(warmupCosineLr(9, 10, 110, 1.0) == Approx(1.0));
  REQUIRE(warmupCosineLr(10, 10, 110, 1.0) == Approx(1.0));
  REQUIRE(warmupCosineLr(60, 10, 110, 1.0) == Approx(0.5));
  REQUIRE(warmupCosineLr(110, 10, 110, 1.0, 0.01) == Approx(0.01));
}
