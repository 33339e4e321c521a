// Episode metrics as a JSON value, for writers that put them inside a larger document (the
// summary line of `sim run`, a run dump's metrics.json). Include this only from .cpp files: it
// pulls in nlohmann/json, which sim's public headers keep out (sim/sim.h).
#pragma once

#include "core/json_reader.h"
#include "sim/metrics.h"

namespace fsd::sim {

// `fsdvln.metrics/1`: the object metricsJson prints.
json::Json metricsToJson(const EpisodeMetrics& metrics, bool with_schema = true);

}  // namespace fsd::sim
