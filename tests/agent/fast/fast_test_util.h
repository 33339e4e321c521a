// Small configs and random networks shared by the fast system's tests.
#pragma once

#include <cstdint>

#include "agent/fast/config.h"
#include "agent/fast/fast_system.h"

namespace fsd::agent::fast::test {

// dim 8, 2 heads, 2 DiT blocks (cross, self), 3 history actions, chunks of 2.
inline Config tinyConfig() {
  Config c;
  c.dim = 8;
  c.heads = 2;
  c.mlp_hidden = 12;
  c.blocks = 2;
  c.freq_dim = 8;
  c.history = 3;
  c.horizon = 2;
  c.diffusion.train_steps = 10;
  c.diffusion.sample_steps = 2;
  return c;
}

// A rows x cols matrix of uniform values in [-1, 1) from Rng(seed).
inline Mat<float> seededMat(std::uint64_t seed, int rows, int cols) {
  nn::Rng rng(seed);
  Mat<float> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = float(rng.uniform(-1, 1));
  return m;
}

// Non-zero modulations and random weights everywhere, so that every part shows in the output.
inline FastSystem<float> randomNet(const Config& c, int contextDim, std::uint64_t seed) {
  FastSystem<float> net(c, contextDim);
  nn::Rng rng(seed);
  net.init(rng, false);
  return net;
}

}  // namespace fsd::agent::fast::test
