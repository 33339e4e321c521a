// The project's one seeded generator. Every draw comes from mt19937_64's raw 64-bit output
// through our own conversions, so that a seed gives the same numbers with every standard library
// and any thread timing. Where two modules once drew differently (a range of one value, normal
// variates), both ways are kept under names that say what they do: the example worlds, the data
// sets and the initial weights are compared byte for byte, so no formula may change.
#pragma once

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <random>
#include <vector>

namespace fsd {

// SplitMix64 finaliser: a well-mixed seed for stream `index` of `seed` (one generator per
// episode, say, so that results do not depend on which thread ran which index).
inline std::uint64_t mixSeed(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  std::uint64_t next() { return engine_(); }
  // [0, 1): the top 53 bits make every double on a 2^-53 lattice equally likely.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  bool chance(double p) { return uniform() < p; }

  // lo..hi inclusive, always exactly one draw (so the stream advances the same whatever the
  // range); a range of one value gives lo. The data set's episodes and instructions use it.
  int integer(int lo, int hi) {
    const std::uint64_t draw = next();
    if (hi <= lo) return lo;
    const auto span = static_cast<std::uint64_t>(hi - lo) + 1;
    return lo + static_cast<int>(draw % span);
  }
  // lo..hi inclusive, drawing only when the range holds more than one value. The city
  // generator uses it.
  int integerIfRange(int lo, int hi) {
    if (hi <= lo) return lo;
    const auto span = static_cast<std::uint64_t>(hi - lo) + 1;
    return lo + static_cast<int>(next() % span);
  }

  // A uniform element, by integer() (always one draw).
  template <class T>
  const T& pick(const std::vector<T>& items) {
    return items[static_cast<std::size_t>(integer(0, static_cast<int>(items.size()) - 1))];
  }
  // A uniform element, by integerIfRange() (no draw from a single item).
  template <class T>
  const T& pickIfRange(const std::vector<T>& items) {
    return items[static_cast<std::size_t>(integerIfRange(0, static_cast<int>(items.size()) - 1))];
  }
  template <class T>
  T pickIfRange(std::initializer_list<T> items) {
    return *(items.begin() + integerIfRange(0, static_cast<int>(items.size()) - 1));
  }

  // Standard normal, Box-Muller keeping only the cosine value: two uniforms per variate,
  // u1 = 1 - uniform() in (0, 1] so the log stays finite. The city generator uses it.
  double normalCosine() {
    const double u1 = 1.0 - uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586476925 * u2);
  }
  // Standard normal, Box-Muller using both values of each pair (the sine one is kept for the
  // next call), u1 redrawn while it is 0. The neural core's initialisers use it.
  double normalPaired() {
    if (hasSpare_) {
      hasSpare_ = false;
      return spare_;
    }
    double u1 = 0;
    while (u1 <= 0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 6.283185307179586476925 * u2;
    spare_ = r * std::sin(a);
    hasSpare_ = true;
    return r * std::cos(a);
  }

 private:
  std::mt19937_64 engine_;
  bool hasSpare_ = false;
  double spare_ = 0;
};

}  // namespace fsd
