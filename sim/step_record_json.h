// The step record as a JSON value, for writers that put records inside a larger document (a
// trajectory). Include this only from .cpp files: it pulls in nlohmann/json, which sim's public
// headers keep out (sim/sim.h).
#pragma once

#include "core/json_reader.h"
#include "sim/step_record.h"

namespace fsd::sim {

// The object stepRecordJson prints.
json::Json stepRecordToJson(const StepRecord& record);

}  // namespace fsd::sim
