#include "agent/eval/detail/eval_files.h"

#include <map>
#include <optional>

#include "core/files.h"
#include "core/table.h"
#include "core/text.h"
#include "sim/metrics_json.h"

namespace fsd::agent::eval::detail {

namespace fs = std::filesystem;
using json::Json;

namespace {

std::string percent(double rate) {
  return fixed(100 * rate) + " %";
}
std::string optionalFixed(const std::optional<double>& v, int decimals) {
  return v ? fixed(*v, decimals) : std::string("n/a");
}

// The end reasons in the summary's order, and the words they are counted under.
constexpr sim::EndReason kReasons[] = {sim::EndReason::Stop, sim::EndReason::Collision,
                                       sim::EndReason::StepLimit, sim::EndReason::OutOfBounds,
                                       sim::EndReason::None};
const char* reasonKey(sim::EndReason r) {
  return r == sim::EndReason::None ? "policy_silent" : sim::toString(r);
}

// The summary's fields that say how the evaluation was made, in the order both summaries list
// them, its paths relative to `out`.
void putProvenance(Json& summary, const fs::path& out, const Provenance& p) {
  summary["policy"] = p.policy;
  Json model = nullptr;
  if (!p.model.empty()) {
    model = Json::object();
    model["file"] = relativeTo(out, p.model);
    model["sha256"] = p.model_sha256;
  }
  summary["model"] = model;
  Json data;
  data["file"] = relativeTo(out, p.data);
  data["sha256"] = p.data_sha256;
  data["episodes_in_file"] = p.episodes_in_file;
  summary["data"] = data;
  summary["episodes"] = p.episodes;
  summary["seed"] = p.seed;
  summary["blank_frames"] = p.blank_frames;
  summary["sample_steps"] = p.sample_steps;
  summary["convention"] = sim::toString(p.convention);
  if (!p.mode.is_null()) summary["mode"] = p.mode;
  if (p.dumps > 0) summary["dumps"] = p.dumps;
}

}  // namespace

Counted countOf(sim::MetricConvention convention, const std::vector<const Result*>& results) {
  Counted c;
  std::vector<sim::EpisodeMetrics> all;
  for (sim::EndReason r : kReasons) c.reasons[reasonKey(r)] = 0;
  for (const Result* r : results) {
    all.push_back(r->metrics);
    ++c.reasons[reasonKey(r->reason)];
    c.wins += r->metrics.success;
  }
  c.report.episodes = static_cast<long long>(results.size());
  c.report.aggregate = sim::aggregate(all);
  c.report.aggregate.convention = convention;
  // A shard may hold no episode (more shards than episodes); an evaluation always holds one.
  if (!results.empty()) c.report.success_interval = wilsonInterval(c.wins, c.report.episodes);
  return c;
}

Json successIntervalJson(const Counted& counted) {
  Json ci;
  ci["method"] = "wilson";
  ci["level"] = 0.95;
  ci["successes"] = counted.wins;
  ci["low"] = sim::roundForFile(counted.report.success_interval.low);
  ci["high"] = sim::roundForFile(counted.report.success_interval.high);
  return ci;
}

namespace {

// episodes.jsonl and timing.jsonl, line by line in the order of `results`.
void writeLines(const fs::path& staging, const std::vector<const Result*>& results) {
  std::string episodesText, timingText;
  for (const Result* r : results) {
    episodesText += r->line.dump() + "\n";
    timingText += r->timing.dump() + "\n";
  }
  writeFileAtomic((staging / "episodes.jsonl").string(), episodesText);
  writeFileAtomic((staging / "timing.jsonl").string(), timingText);
}

}  // namespace

Result resultFrom(const std::string& source, Json line, Json timing, const std::string& pointer) {
  Result r;
  json::ObjectReader reader(source, line, pointer);
  r.metrics = sim::metricsFromJson(source, reader.require("metrics", "an object"),
                                   reader.pointerOf("metrics"));
  const Json& reason = reader.require("reason", "an end reason or null");
  if (!reason.is_null()) {
    const auto word =
        reason.is_string() ? sim::parseEndReason(reason.get<std::string>()) : std::nullopt;
    if (!word) reader.failAt("reason", "stop, collision, step_limit, out_of_bounds or null");
    r.reason = *word;
  }
  r.line = std::move(line);
  r.timing = std::move(timing);
  return r;
}

EvalReport writeEvaluation(const std::string& stagingPath, const fs::path& out, const Provenance& p,
                           const std::vector<const Result*>& results) {
  // Everything by index: the same bytes whatever the threads, the ranks, the order episodes
  // finished in, how many runs it took, or how many shards it came from.
  Counted counted = countOf(p.convention, results);
  EvalReport& report = counted.report;
  const long long count = report.episodes;

  Json summary;
  summary["schema"] = kSummarySchema;
  putProvenance(summary, out, p);
  summary["metrics"] = sim::aggregateToJson(report.aggregate);
  summary["success_rate_ci95"] = successIntervalJson(counted);
  Json ends = Json::object();
  for (sim::EndReason r : kReasons) ends[reasonKey(r)] = counted.reasons[reasonKey(r)];
  summary["end_reasons"] = ends;

  const sim::AggregateMetrics& a = report.aggregate;
  const std::string dataFile = summary["data"]["file"].get<std::string>();
  Table table({{"field", Table::Align::Left}, {"value", Table::Align::Left}});
  table.addRow({"policy", p.policy + (p.blank_frames ? " (blank frames)" : "")});
  table.addRow({"model", p.model.empty() ? std::string("none")
                                         : summary["model"]["file"].get<std::string>() +
                                               " (sha256 " + p.model_sha256 + ")"});
  table.addRow({"data", dataFile + " (sha256 " + p.data_sha256 + ")"});
  table.addRow({"episodes", std::to_string(count) + " of " + std::to_string(p.episodes_in_file)});
  table.addRow({"seed", std::to_string(p.seed)});
  if (p.sample_steps > 0) table.addRow({"sample steps (K)", std::to_string(p.sample_steps)});
  table.addRow({"convention", sim::toString(p.convention)});
  if (!p.mode.is_null()) table.addRow({"mode", p.mode.dump()});
  table.addRow({"SR", percent(a.success_rate) + " (95 % Wilson interval " +
                          percent(report.success_interval.low) + " to " +
                          percent(report.success_interval.high) + ")"});
  table.addRow({"OSR", percent(a.oracle_success_rate)});
  table.addRow({"SPL", optionalFixed(a.spl, 3)});
  table.addRow({"NE", fixed(a.ne_m, 2) + " m"});
  table.addRow({"nDTW", optionalFixed(a.ndtw, 3)});
  table.addRow({"SDTW", optionalFixed(a.sdtw, 3)});
  table.addRow({"collision rate", percent(a.collision_rate)});
  table.addRow({"steps (mean)", fixed(a.steps, 1)});
  table.addRow({"path length (mean)", fixed(a.path_length_m, 1) + " m"});
  table.addRow({"mission time (mean)", fixed(a.mission_time_s, 1) + " s"});
  std::string endText;
  for (const auto& [key, n] : ends.items()) {
    endText += (endText.empty() ? "" : ", ") + key + " " + std::to_string(n.get<long long>());
  }
  table.addRow({"end reasons", endText});
  const std::string markdown = "# Evaluation: " + p.policy + " on " + dataFile + " (" +
                               sim::toString(p.convention) + " metrics)\n\n" + table.markdown();

  const fs::path staging(stagingPath);
  writeLines(staging, results);
  writeFileAtomic((staging / "summary.md").string(), markdown);
  writeFileAtomic((staging / "summary.json").string(), json::dumpReadable(summary));
  return counted.report;
}

EvalReport writeShard(const std::string& stagingPath, const fs::path& out, const Provenance& p,
                      const cluster::Shard& shard, const std::vector<const Result*>& results) {
  const EvalReport report = countOf(p.convention, results).report;
  Json summary;
  summary["schema"] = kShardSchema;
  Json s;
  s["index"] = shard.index;
  s["count"] = shard.count;
  summary["shard"] = s;
  summary["shard_episodes"] = report.episodes;
  putProvenance(summary, out, p);
  const fs::path staging(stagingPath);
  writeLines(staging, results);
  writeFileAtomic((staging / "summary.json").string(), json::dumpReadable(summary));
  return report;
}

std::vector<long long> shardIndices(long long episodes, const cluster::Shard& shard) {
  return cluster::shareOf(episodes, shard.index, shard.count);
}

std::string shardWords(long long episodes, const cluster::Shard& shard) {
  return "the episodes i < " + std::to_string(episodes) + " with i % " +
         std::to_string(shard.count) + " == " + std::to_string(shard.index);
}

std::string figures(const EvalReport& r) {
  const sim::AggregateMetrics& a = r.aggregate;
  return "SR " + percent(a.success_rate) + " [" + percent(r.success_interval.low) + ", " +
         percent(r.success_interval.high) + "], OSR " + percent(a.oracle_success_rate) + ", SPL " +
         optionalFixed(a.spl, 3) + ", NE " + fixed(a.ne_m, 1) + " m, collisions " +
         percent(a.collision_rate);
}

Json parseJsonLine(const std::string& content, const std::string& file, int line) {
  try {
    return json::parse(content, file);
  } catch (const Error& err) {
    // parse() counts lines within the one line it saw; name the file's line instead.
    std::string msg = err.what();
    const std::string prefix = file + ":1:";
    if (msg.rfind(prefix, 0) == 0) {
      msg = file + ":" + std::to_string(line) + ":" + msg.substr(prefix.size());
    }
    throw Error(msg);
  }
}

fs::path absoluteFolder(const std::string& path) {
  fs::path p = fs::absolute(path).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}

std::string relativeTo(const fs::path& folder, const std::string& path) {
  const fs::path rel = fs::absolute(path).lexically_normal().lexically_relative(folder);
  return rel.empty() ? fs::absolute(path).lexically_normal().string() : rel.generic_string();
}

}  // namespace fsd::agent::eval::detail
