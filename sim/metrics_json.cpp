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

EpisodeMetrics metricsFromJson(const std::string& source, const Json& value,
                               const std::string& pointer) {
  json::ObjectReader r(source, value, pointer);
  if (const Json* schema = r.get("schema"); schema && *schema != kMetricsSchema) {
    json::failValue(source, r.pointerOf("schema"), std::string("\"") + kMetricsSchema + "\"",
                    *schema);
  }
  EpisodeMetrics m;
  const std::string word = r.string("convention");
  try {
    m.convention = requireConvention(word);
  } catch (const Error&) {
    r.failAt("convention", "a metrics convention");
  }
  auto flag = [&](const char* key) {
    const Json& v = r.require(key, "true or false");
    if (!v.is_boolean()) r.failAt(key, "true or false");
    return v.get<bool>();
  };
  auto nullable = [&](const char* key) -> std::optional<double> {
    const Json& v = r.require(key, "a number or null");
    if (v.is_null()) return std::nullopt;
    return json::finiteNumber(source, r.pointerOf(key), v, "a number or null");
  };
  m.ne_m = r.number("ne_m");
  m.success = flag("success");
  m.oracle_success = flag("oracle_success");
  m.spl = nullable("spl");
  m.ndtw = nullable("ndtw");
  m.sdtw = nullable("sdtw");
  m.path_length_m = r.number("path_length_m");
  m.steps = static_cast<int>(r.integer("steps", 0, 100000000));
  m.collided = flag("collided");
  m.mission_time_s = r.number("mission_time_s");
  r.finish();
  return m;
}

std::string metricsJson(const EpisodeMetrics& m, bool with_schema) {
  return metricsToJson(m, with_schema).dump();
}

std::string aggregateJson(const AggregateMetrics& m) {
  return json::dumpReadable(aggregateToJson(m));
}

Json aggregateToJson(const AggregateMetrics& m) {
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
  return j;
}

}  // namespace fsd::sim
