// The normalisation statistics as a JSON value, for writers that put them inside a larger
// document (`fsdvln model info --json`). Include from .cpp files only: it pulls in nlohmann/json
// through core/json_reader.h.
#pragma once

#include "agent/fast/actions.h"
#include "core/json_reader.h"

namespace fsd::agent::fast {

// The object normalizationJson prints.
json::Json normalizationToJson(const Normalization& n);

}  // namespace fsd::agent::fast
