// The fast system's sizes and its diffusion schedule (docs/internals/agent.md has the reasons
// for each default). The width of VL_sf (the context) comes from the slow system.
#pragma once

#include <optional>
#include <string>

#include "core/config_problem.h"
#include "core/extras.h"

namespace fsd::agent::fast {

struct DiffusionConfig {
  int train_steps = 1000;  // T: steps of the cosine schedule the network is trained on
  int sample_steps = 4;    // K: deterministic DDIM passes per inference call
  Extras extras;
};

struct Config {
  int dim = 128;         // DiT width, and of the SED/AED/ADD hidden layers
  int heads = 4;         // dim must be a multiple of heads
  int mlp_hidden = 256;  // DiT blocks' MLP width
  int blocks = 4;        // DiT blocks, alternating cross-attention (first) and self-attention
  int freq_dim = 256;    // width of the DiT's sinusoidal diffusion-step embedding (even)
  int history = 8;       // N: previous actions the AED embeds (a 90 deg turn and 5 more moves)
  int horizon = 1;       // H: actions per chunk, 1, 2 or 4
  DiffusionConfig diffusion;
  Extras extras;

  // State token, N history tokens, H action tokens: one DiT pass's sequence.
  int tokens() const { return 1 + history + horizon; }
};

// The first impossible value (core/config_problem.h); `field` may be nested:
// "diffusion/sample_steps".
std::optional<ConfigProblem> findProblem(const Config& config);
void checkConfig(const Config& config, const std::string& label);

}  // namespace fsd::agent::fast
