// Small configs shared by the fast system's tests.
#pragma once

#include "agent/fast/config.h"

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

}  // namespace fsd::agent::fast::test
