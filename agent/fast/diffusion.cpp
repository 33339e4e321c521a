#include "agent/fast/diffusion.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fsd::agent::fast {

namespace {
constexpr double kHalfPi = 1.5707963267948966;
constexpr double kCosineOffset = 0.008;
double cosineF(double t) {
  const double c = std::cos(kHalfPi * (t + kCosineOffset) / (1 + kCosineOffset));
  return c * c;
}
}  // namespace

double alphaBar(int k, int trainSteps) {
  if (k < 0 || k >= trainSteps) throw std::out_of_range("alphaBar: step outside the schedule");
  if (k == trainSteps - 1) return 0.0;  // cos(pi/2) is 6e-17, not 0: pure noise exactly
  return std::clamp(cosineF(double(k + 1) / trainSteps) / cosineF(0.0), 0.0, 1.0);
}

std::vector<int> samplingSteps(int trainSteps, int sampleSteps) {
  if (sampleSteps < 1 || sampleSteps > trainSteps)
    throw std::invalid_argument("samplingSteps: need 1 <= K <= T");
  std::vector<int> out;
  for (int i = 0; i < sampleSteps; ++i)
    out.push_back(int((long long)(sampleSteps - i) * trainSteps / sampleSteps) - 1);
  return out;
}

template <typename T>
void addNoise(const T* clean, const T* noise, double alphaBar, int n, T* x) {
  const T a = T(std::sqrt(alphaBar)), b = T(std::sqrt(1 - alphaBar));
  for (int i = 0; i < n; ++i) x[i] = a * clean[i] + b * noise[i];
}

template <typename T>
void ddimStep(T* x, const T* x0, double from, double to, int n) {
  const double sf = std::sqrt(from), nf = std::sqrt(std::max(1 - from, 1e-12));
  const double st = std::sqrt(to), nt = std::sqrt(1 - to);
  for (int i = 0; i < n; ++i) {
    const double eps = (double(x[i]) - sf * double(x0[i])) / nf;
    x[i] = T(st * double(x0[i]) + nt * eps);
  }
}

template <typename T>
void gaussianNoise(Rng& rng, T* out, int n) {
  for (int i = 0; i < n; ++i) out[i] = T(rng.normalPaired());
}

#define FSD_FAST_INSTANTIATE(T)                                   \
  template void addNoise<T>(const T*, const T*, double, int, T*); \
  template void ddimStep<T>(T*, const T*, double, double, int);   \
  template void gaussianNoise<T>(Rng&, T*, int);
FSD_FAST_INSTANTIATE(float)
FSD_FAST_INSTANTIATE(double)

}  // namespace fsd::agent::fast
