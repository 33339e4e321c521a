// A baseline's configuration, `fsdvln.baseline_config/1` (the "config" of its model file and
// the "baseline" object of its training config): which baseline, and its sizes. Every field is
// optional; the defaults are the trained baselines' sizes (docs/internals/baselines.md).
#pragma once

#include <optional>
#include <string>

#include "agent/slow/config.h"
#include "core/extras.h"

namespace fsd::agent::baselines {

inline constexpr const char* kBaselineConfigSchema = "fsdvln.baseline_config/1";

// random: uniform over the moves, stopping at the train split's stop frequency; reactive: the
// slow system with a classification head, one primitive per frame; seq2seq (Anderson et al.
// 2018) and cma (Krantz et al. 2020): recurrent agents over the instruction and the frames.
enum class Kind { Random, Reactive, Seq2Seq, Cma };
const char* toString(Kind k);  // "random", "reactive", "seq2seq", "cma"
std::optional<Kind> parseKind(const std::string& s);
bool isRecurrent(Kind k);

struct Config {
  Kind kind = Kind::Seq2Seq;
  // seq2seq, cma: the width of the token, action, state and patch embeddings, and the LSTMs'.
  int dim = 64;
  int hidden = 128;
  int image_size = 48, patch = 16;
  int max_text_tokens = 256;
  // reactive: the head's hidden width, and the slow system's sizes.
  int head_hidden = 128;
  slow::Config slow = slow::compactConfig();  // fsd default preset's slow system
  Extras extras;

  // The square frame the policy asks for.
  int imageSize() const { return kind == Kind::Reactive ? slow.image_size : image_size; }
  int maxTextTokens() const {
    return kind == Kind::Reactive ? slow.max_text_tokens : max_text_tokens;
  }
};

// Errors: "LABEL: /hidden: expected an integer from 8 to 1024, got 3" (parse errors
// LABEL:LINE:COL).
Config parseConfig(const std::string& text, const std::string& label);
std::string configJson(const Config& config);  // schema first
void checkConfig(const Config& config, const std::string& label);

}  // namespace fsd::agent::baselines
