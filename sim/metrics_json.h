// Episode metrics as a JSON value, for writers that put them inside a larger document (the
// summary line of `sim run`, a run dump's metrics.json). Include this only from .cpp files: it
// pulls in nlohmann/json, which sim's public headers keep out (sim/sim.h).
#pragma once

#include "core/json_reader.h"
#include "sim/metrics.h"

namespace fsd::sim {

// `fsdvln.metrics/1`: the object metricsJson prints.
json::Json metricsToJson(const EpisodeMetrics& metrics, bool with_schema = true);
// Reads what metricsToJson writes (the schema optional), for files that keep per-episode metrics
// to aggregate later (an evaluation's journal). Errors name `source` and the field's pointer
// under `pointer`. What it reads back is the rounded value the file states.
EpisodeMetrics metricsFromJson(const std::string& source, const json::Json& value,
                               const std::string& pointer);
// The aggregate as aggregateJson prints it, as a value to put inside a larger document.
json::Json aggregateToJson(const AggregateMetrics& metrics);

}  // namespace fsd::sim
