// The baseline config as a JSON value, for the files that nest it (a training config's
// "baseline"). Include from .cpp files only: it pulls in nlohmann/json.
#pragma once

#include "agent/baselines/config.h"
#include "core/json_reader.h"

namespace fsd::agent::baselines {

json::Json configToJson(const Config& config);
// "schema" optional at `pointer`; "policy" required.
Config readConfigObject(const std::string& label, const json::Json& value,
                        const std::string& pointer);

}  // namespace fsd::agent::baselines
