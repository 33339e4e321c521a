// A vocabulary and tiny configs for the model's tests.
#pragma once

#include <string>
#include <vector>

#include "agent/model/config.h"
#include "instructions/tokenizer.h"

namespace fsd::agent::model::test {

inline instructions::Tokenizer smallVocab() {
  return instructions::Tokenizer::build(
      {"Take off and rise to about 20 metres, then turn left at the red tower.",
       "Fly forward until you reach the grey pagoda-shaped building and stop.",
       "Bear slightly right; keep going past the white dome on your left."});
}

// Both systems at width 8 (the fast system's context is the slow system's width).
inline Config tinyConfig() {
  Config c;
  c.slow.dim = 8;
  c.slow.heads = 2;
  c.slow.mlp_hidden = 12;
  c.slow.text_blocks = 1;
  c.slow.fusion_blocks = 1;
  c.slow.queries = 2;
  c.slow.image_size = 8;
  c.slow.patch = 4;
  c.slow.max_text_tokens = 12;
  c.fast.dim = 8;
  c.fast.heads = 2;
  c.fast.mlp_hidden = 12;
  c.fast.blocks = 2;
  c.fast.freq_dim = 8;
  c.fast.history = 2;
  c.fast.horizon = 2;
  c.fast.diffusion.train_steps = 20;
  c.fast.diffusion.sample_steps = 2;
  return c;
}

}  // namespace fsd::agent::model::test
