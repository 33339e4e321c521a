#include "agent/baselines/baseline_info.h"

#include "agent/baselines/config_json.h"
#include "agent/fast/normalization_json.h"
#include "core/json_reader.h"
#include "core/text.h"

namespace fsd::agent::baselines {

std::string baselineInfoText(const BaselineModel& model, const std::string& file) {
  std::string out;
  const auto line = [&](const std::string& label, const std::string& text) {
    out += format("%-14s %s\n", label.c_str(), text.c_str());
  };
  line("model", file + " (" + kBaselineModelSchema + ")");
  line("policy", toString(model.kind()));
  line("provenance", model.provenance);
  line("vocabulary", std::to_string(model.vocab.size()) + " tokens");
  std::string fields;
  const json::Json config = configToJson(model.config());
  for (const auto& [key, value] : config.items())
    if (key != "schema" && key != "policy")
      fields += (fields.empty() ? "" : ", ") + key + " " + value.dump();
  line("config", fields);
  const std::int64_t total = model.parameterCount();
  line("parameters",
       std::to_string(total) + " (" + fixed(double(total) * 4 / 1e6, 2) + " MB as F32)");
  if (model.kind() == Kind::Random)
    line("stop", "probability " + fixed(model.stopProbability(), 6) + " per action");
  line("normalization", "source " + model.normalization.source);
  return out;
}

std::string baselineInfoJson(const BaselineModel& model, const std::string& file) {
  json::Json doc = json::Json::object();
  doc["schema"] = "fsdvln.model_info/1";
  doc["file"] = file;
  doc["model_schema"] = kBaselineModelSchema;
  doc["provenance"] = json::parse(model.provenance, file + " (metadata \"provenance\")");
  doc["vocab_size"] = model.vocab.size();
  doc["config"] = configToJson(model.config());
  doc["parameters"] =
      json::Json::array({{{"part", toString(model.kind())}, {"params", model.parameterCount()}}});
  doc["total_parameters"] = model.parameterCount();
  doc["normalization"] = fast::normalizationToJson(model.normalization);
  return doc.dump() + "\n";
}

}  // namespace fsd::agent::baselines
