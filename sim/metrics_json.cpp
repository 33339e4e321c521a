#include "sim/metrics_json.h"

namespace fsd::sim {

using json::Json;

namespace {
Json number(double v) {
  return roundForFile(v);
}
Json optional(const std::optional<double>& v) {
  return v ? number(*v) : Json(nullptr);
}
}  // namespace

Json metricsToJson(const EpisodeMetrics& m, bool with_schema) {
  Json j;
  if (with_schema) j["schema"] = kMetricsSchema;
  j["convention"] = toString(m.convention);
  j["ne_m"] = number(m.ne_m);
  j["success"] = m.success;
  j["oracle_success"] = m.oracle_success;
  j["spl"] = optional(m.spl);
  j["ndtw"] = optional(m.ndtw);
  j["sdtw"] = optional(m.sdtw);
  j["path_length_m"] = number(m.path_length_m);
  j["steps"] = m.steps;
  j["collided"] = m.collided;
  j["mission_time_s"] = number(m.mission_time_s);
  return j;
}

std::string metricsJson(const EpisodeMetrics& m, bool with_schema) {
  return metricsToJson(m, with_schema).dump();
}

std::string aggregateJson(const AggregateMetrics& m) {
  Json j;
  j["schema"] = kMetricsSchema;
  j["convention"] = toString(m.convention);
  j["episodes"] = m.episodes;
  j["success_rate"] = number(m.success_rate);
  j["oracle_success_rate"] = number(m.oracle_success_rate);
  j["spl"] = optional(m.spl);
  j["ne_m"] = number(m.ne_m);
  j["ndtw"] = optional(m.ndtw);
  j["sdtw"] = optional(m.sdtw);
  j["path_length_m"] = number(m.path_length_m);
  j["steps"] = number(m.steps);
  j["collision_rate"] = number(m.collision_rate);
  j["mission_time_s"] = number(m.mission_time_s);
  return json::dumpReadable(j);
}

}  // namespace fsd::sim
