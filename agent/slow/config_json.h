// The slow system's config as a JSON object, for the files that nest it (the model config).
// Include from .cpp files only: it pulls in nlohmann/json through core/json_reader.h.
#pragma once

#include <string>

#include "agent/slow/config.h"
#include "core/json_reader.h"

namespace fsd::agent::slow {

// Every field optional (defaults of Config); unknown fields kept in extras with a warning; an
// impossible size fails as "SOURCE: POINTER/FIELD: expected ..., got ...".
Config readConfig(const std::string& source, const json::Json& value, const std::string& pointer);
json::Json configJson(const Config& config);

}  // namespace fsd::agent::slow
