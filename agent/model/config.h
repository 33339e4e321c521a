// The agent's configuration file, `fsdvln.agent_config/1`: the slow and the fast system's
// sizes, nested as they are in code. Every field is optional (the defaults are the shipped
// sizes); unknown fields are kept with a warning. The same text is a model file's "config".
#pragma once

#include <string>

#include "agent/fast/config.h"
#include "agent/slow/config.h"
#include "core/extras.h"

namespace fsd::agent::model {

inline constexpr const char* kConfigSchema = "fsdvln.agent_config/1";

struct Config {
  slow::Config slow;
  fast::Config fast;
  Extras extras;
};

// Errors: "LABEL: /fast/heads: expected a divisor of dim (128), got 3" (parse errors
// LABEL:LINE:COL), as every file of the project.
Config parseConfig(const std::string& text, const std::string& label);
Config loadConfig(const std::string& path);
// The file's text (one top-level field per line), schema first.
std::string configJson(const Config& config);

}  // namespace fsd::agent::model
