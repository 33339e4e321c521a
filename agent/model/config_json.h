// The agent config as a JSON value, for writers that put it inside a larger document
// (`fsdvln model info --json`). Include from .cpp files only: it pulls in nlohmann/json through
// core/json_reader.h.
#pragma once

#include "agent/model/config.h"
#include "core/json_reader.h"

namespace fsd::agent::model {

// The object configJson prints: schema, slow, fast, unknown fields.
json::Json configToJson(const Config& config);
// The same object nested at `pointer` of a larger document (a training config's "model"):
// "schema" optional, then as parseConfig; fields left out take the default sizes.
Config readConfigObject(const std::string& label, const json::Json& value,
                        const std::string& pointer);

}  // namespace fsd::agent::model
