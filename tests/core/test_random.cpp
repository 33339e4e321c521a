#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <set>

#include "core/random.h"

using fsd::Rng;

// The formulas are fixed: the example worlds, the data sets and the initial weights are compared
// byte for byte, so each draw is checked against the raw engine it is built on.
TEST_CASE("uniform takes the top 53 bits of one raw draw", "[core][random]") {
  Rng rng(123);
  std::mt19937_64 raw(123);
  for (int i = 0; i < 100; ++i) {
    const double u = rng.uniform();
    CHECK(u == static_cast<double>(raw() >> 11) / 9007199254740992.0);
    CHECK(u >= 0);
    CHECK(u < 1);
  }
}

TEST_CASE("integer always draws once, integerIfRange skips a single value", "[core][random]") {
  Rng a(5), b(5);
  std::mt19937_64 raw(5);
  CHECK(a.integer(3, 3) == 3);
  raw();                               // the draw integer() consumed
  CHECK(b.integerIfRange(3, 3) == 3);  // consumed nothing
  const int x = a.integer(0, 9);
  CHECK(x == static_cast<int>(raw() % 10));
  Rng c(5);
  CHECK(b.integerIfRange(0, 9) == c.integer(0, 9));
  // An empty range gives lo instead of dividing by zero.
  CHECK(a.integer(4, 2) == 4);
  CHECK(a.integerIfRange(4, 2) == 4);
}

TEST_CASE("integer covers its inclusive range", "[core][random]") {
  Rng rng(9);
  std::set<int> seen;
  for (int i = 0; i < 400; ++i) seen.insert(rng.integer(-2, 2));
  CHECK(seen == std::set<int>{-2, -1, 0, 1, 2});
}

TEST_CASE("the two normal formulas are what their names say", "[core][random]") {
  Rng a(77), u(77);
  const double n = a.normalCosine();
  const double u1 = 1.0 - u.uniform();
  const double u2 = u.uniform();
  CHECK(n == std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586476925 * u2));

  Rng p(78), v(78);
  const double first = p.normalPaired();
  const double second = p.normalPaired();
  const double w1 = v.uniform();
  const double w2 = v.uniform();
  const double r = std::sqrt(-2.0 * std::log(w1));
  CHECK(first == r * std::cos(6.283185307179586476925 * w2));
  CHECK(second == r * std::sin(6.283185307179586476925 * w2));
  // The pair used two uniforms in all; the third call starts a new pair.
  CHECK(p.uniform() == v.uniform());
}

TEST_CASE("normal variates have unit variance", "[core][random]") {
  Rng rng(1);
  double s = 0, s2 = 0, t = 0, t2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normalCosine(), y = rng.normalPaired();
    s += x, s2 += x * x, t += y, t2 += y * y;
  }
  CHECK(std::abs(s / n) < 0.03);
  CHECK(std::abs(s2 / n - 1) < 0.05);
  CHECK(std::abs(t / n) < 0.03);
  CHECK(std::abs(t2 / n - 1) < 0.05);
}

TEST_CASE("mixSeed gives distinct, fixed streams", "[core][random]") {
  CHECK(fsd::mixSeed(7, 0) == fsd::mixSeed(7, 0));
  CHECK(fsd::mixSeed(7, 0) != fsd::mixSeed(7, 1));
  CHECK(fsd::mixSeed(7, 0) != fsd::mixSeed(8, 0));
  // SplitMix64 of seed + golden ratio: the value the data sets were built with.
  CHECK(fsd::mixSeed(0, 0) == 0xE220A8397B1DCDAFULL);
}

TEST_CASE("pick uses integer, pickIfRange integerIfRange", "[core][random]") {
  const std::vector<int> one{42}, many{1, 2, 3, 4};
  Rng a(3), b(3);
  CHECK(a.pick(one) == 42);
  CHECK(b.pickIfRange(one) == 42);
  CHECK(a.uniform() != b.uniform());  // a consumed a draw for the single item, b did not
  Rng c(3), d(3);
  CHECK(c.pick(many) == d.pickIfRange(many));
  CHECK(Rng(4).pickIfRange({7, 8, 9}) == Rng(4).pickIfRange(std::vector<int>{7, 8, 9}));
}
