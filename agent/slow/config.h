// The slow system's sizes (docs/internals/agent.md has the reasons for each default). The
// vocabulary size is not here: it comes from the model's vocabulary, never from a file.
#pragma once

#include <optional>
#include <string>

#include "core/config_problem.h"
#include "core/extras.h"

namespace fsd::agent::slow {

struct Config {
  int dim = 128;              // width of every token and of VL_sf
  int heads = 4;              // dim must be a multiple of heads
  int mlp_hidden = 512;       // MLP width of the text and fusion blocks
  int text_blocks = 2;        // instruction-only encoder blocks (once per episode)
  int fusion_blocks = 2;      // per-frame blocks: queries + patches, cross-attending to the text
  int queries = 8;            // M: learned query tokens, the length of VL_sf
  int image_size = 96;        // frames are image_size x image_size RGB
  int patch = 16;             // patch side; image_size must be a multiple of it
  int max_text_tokens = 256;  // longest instruction (BOS and EOS included); longer is cut
  Extras extras;              // unknown fields of a config file, kept for the round trip

  int patches() const { return (image_size / patch) * (image_size / patch); }
};

// The compact sizes that fsd's `default` training preset trains (width 64, 48 x 48 frames;
// docs/internals/train.md has why), and the reactive baseline's slow system.
Config compactConfig();

// The first impossible value (core/config_problem.h).
std::optional<ConfigProblem> findProblem(const Config& config);
// Throws fsd::Error "LABEL: FIELD: expected ..., got VALUE" on the first problem.
void checkConfig(const Config& config, const std::string& label);

}  // namespace fsd::agent::slow
