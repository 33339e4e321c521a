// The fast system's diffusion (paper Sec. 3.2, eq. 5): training noise
// a^k = sqrt(alpha_k) a + sqrt(1 - alpha_k) eps, the network predicting the clean chunk, and
// deterministic DDIM sampling (eta = 0) over K of the T steps.
#pragma once

#include <vector>

#include "core/random.h"

namespace fsd::agent::fast {

// The cosine schedule (Nichol & Dhariwal 2021) as cumulative alpha:
// alpha_k = f(k + 1) / f(0), f(t) = cos^2(pi / 2 (t / T + s) / (1 + s)), s = 0.008, for
// k = 0..T-1: alpha_0 ~ 1 (nearly clean), alpha_{T-1} = 0 (pure noise, where sampling starts).
double alphaBar(int k, int trainSteps);

// The steps DDIM visits, noisiest first: tau_i = floor((K - i) T / K) - 1, i = 0..K-1
// (T = 1000, K = 4: 999, 749, 499, 249). The last pass's clean prediction is the output.
std::vector<int> samplingSteps(int trainSteps, int sampleSteps);

// x = sqrt(alphaBar) clean + sqrt(1 - alphaBar) noise, n values.
template <typename T>
void addNoise(const T* clean, const T* noise, double alphaBar, int n, T* x);

// One DDIM update from x at alpha `from` to alpha `to` given the predicted clean x0:
// eps = (x - sqrt(from) x0) / sqrt(1 - from), x = sqrt(to) x0 + sqrt(1 - to) eps.
template <typename T>
void ddimStep(T* x, const T* x0, double from, double to, int n);

// n standard normal values from the generator (Box-Muller pairs, core's normalPaired), so that a
// seed gives the same noise with every standard library.
template <typename T>
void gaussianNoise(Rng& rng, T* out, int n);

}  // namespace fsd::agent::fast
