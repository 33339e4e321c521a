#include "agent/model/model_info.h"

#include "agent/fast/normalization_json.h"
#include "agent/fast/state.h"
#include "agent/model/config_json.h"
#include "core/json_reader.h"
#include "core/table.h"
#include "core/text.h"

namespace fsd::agent::model {

namespace {

constexpr double kF32Bytes = 4;

// "dim 128, heads 4, ..., diffusion.sample_steps 4": a config section on one line, nested
// objects flattened, so that the text shows every field the file holds.
void flatten(const json::Json& object, const std::string& prefix, std::string& out) {
  for (const auto& [key, value] : object.items()) {
    if (value.is_object()) {
      flatten(value, prefix + key + ".", out);
      continue;
    }
    out += (out.empty() ? "" : ", ") + prefix + key + " " + value.dump();
  }
}

void addNormalizerRows(Table& table, const char* kind, const fast::Normalizer& n,
                       const char* const* names) {
  for (int d = 0; d < n.dims(); ++d) {
    const auto i = std::size_t(d);
    table.addRow({kind, names[d], fixed(n.mean[i], 3), fixed(n.std[i], 3), fixed(n.low[i], 3),
                  fixed(n.high[i], 3)});
  }
}

}  // namespace

std::string modelInfoText(const FsdModel& model, const std::string& file) {
  std::string out;
  const auto line = [&](const std::string& label, const std::string& text) {
    out += format("%-14s %s\n", label.c_str(), text.c_str());
  };
  line("model", file + " (" + kModelSchema + ")");
  line("provenance", model.provenance);
  line("vocabulary", std::to_string(model.vocab.size()) + " tokens");
  const json::Json config = configToJson(model.config());
  for (const auto& [key, value] : config.items()) {
    if (key == "schema") continue;
    std::string fields;
    if (value.is_object()) {
      flatten(value, "", fields);
    } else {
      fields = value.dump();  // an unknown top-level field, kept
    }
    line(key, fields);
  }
  const std::int64_t total = model.parameterCount();
  line("parameters",
       std::to_string(total) + " (" + fixed(double(total) * kF32Bytes / 1e6, 2) + " MB as F32)");

  out += "\n";
  Table parts({{"part", Table::Align::Left}, {"parameters"}, {"share", Table::Align::Right, 0, 2}});
  for (const FsdModel::PartCount& p : model.parameterCounts()) {
    parts.addRow(
        {p.part, std::to_string(p.params), fixed(100.0 * double(p.params) / double(total)) + " %"});
  }
  parts.addRow({"total", std::to_string(total), "100.0 %"});
  out += parts.text();

  const fast::Normalization& n = model.normalization;
  out += "\n";
  line("normalization", "source " + n.source + ", clip percentiles " + fixed(n.low_percentile) +
                            " to " + fixed(n.high_percentile));
  Table stats({{"kind", Table::Align::Left},
               {"dimension", Table::Align::Left},
               {"mean"},
               {"std"},
               {"low"},
               {"high"}});
  addNormalizerRows(stats, "action", n.action, fast::actionDimNames().data());
  addNormalizerRows(stats, "state", n.state, fast::stateDimNames().data());
  out += stats.text();
  return out;
}

std::string modelInfoJson(const FsdModel& model, const std::string& file) {
  json::Json doc = json::Json::object();
  doc["schema"] = "fsdvln.model_info/1";
  doc["file"] = file;
  doc["model_schema"] = kModelSchema;
  // Stored as JSON text in the file's metadata; load() checked that it is an object.
  doc["provenance"] = json::parse(model.provenance, file + " (metadata \"provenance\")");
  doc["vocab_size"] = model.vocab.size();
  doc["config"] = configToJson(model.config());
  json::Json parts = json::Json::array();
  for (const FsdModel::PartCount& p : model.parameterCounts()) {
    parts.push_back({{"part", p.part}, {"params", p.params}});
  }
  doc["parameters"] = parts;
  doc["total_parameters"] = model.parameterCount();
  doc["normalization"] = fast::normalizationToJson(model.normalization);
  return doc.dump() + "\n";
}

}  // namespace fsd::agent::model
