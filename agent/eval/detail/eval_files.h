// agent/eval's own: what an evaluation folder holds and how it is written, shared by the end of
// evaluate() (a whole evaluation or one shard of it) and by `eval merge` (agent/eval/merge.h),
// so that a run, a resumed run and a merge of shards write the same bytes from the same
// episodes. Included only by agent/eval's .cpp files (it pulls in nlohmann/json).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "agent/eval/evaluation.h"
#include "core/cluster.h"
#include "core/json_reader.h"
#include "sim/metrics.h"

namespace fsd::agent::eval::detail {

// What one finished episode leaves: its episodes.jsonl object and its timing.jsonl object, as
// the journal stores them, and what the summary counts, read back from the first so that a
// resumed run, an uninterrupted one and a merge aggregate the same (rounded) numbers.
struct Result {
  json::Json line;
  json::Json timing;
  sim::EpisodeMetrics metrics;
  sim::EndReason reason = sim::EndReason::None;
};
// Reads `metrics` and `reason` back from an episodes.jsonl object; errors name `source` and the
// line's pointer in it (a journal entry's "/episode", an episodes.jsonl line's "").
Result resultFrom(const std::string& source, json::Json line, json::Json timing,
                  const std::string& pointer = "/episode");

// How an evaluation was made, as its summary states it: the same fields whether one run wrote
// the folder or `eval merge` put it together from shards.
struct Provenance {
  std::string policy;
  std::string model;  // absolute and normal; "" for none
  std::string model_sha256;
  std::string data;  // absolute and normal
  std::string data_sha256;
  long long episodes_in_file = 0;
  long long episodes = 0;  // evaluated, after --limit (all shards together)
  std::uint64_t seed = 0;
  bool blank_frames = false;
  int sample_steps = 0;
  sim::MetricConvention convention = sim::MetricConvention::Textbook;
  json::Json mode;      // the dual-system runtime's mode object; null for a synchronous policy
  long long dumps = 0;  // the first `dumps` episodes have a run dump (0: none)
};

// What a summary counts of `results`: the aggregate in `convention`, the successes and the
// Wilson interval of the success rate, and the end reasons.
struct Counted {
  EvalReport report;
  long long wins = 0;
  std::map<std::string, long long> reasons;
};
Counted countOf(sim::MetricConvention convention, const std::vector<const Result*>& results);
// summary.json's "success_rate_ci95" object of a count.
json::Json successIntervalJson(const Counted& counted);

// Writes episodes.jsonl, timing.jsonl, summary.json (fsdvln.eval/1) and summary.md into
// `staging` from `results` (every episode, in index order), the summary's paths relative to
// `out` (the folder's final place). The report's `summary` line is left to the caller.
EvalReport writeEvaluation(const std::string& staging, const std::filesystem::path& out,
                           const Provenance& p, const std::vector<const Result*>& results);

// The same for one shard of an evaluation: episodes.jsonl and timing.jsonl of its episodes (in
// index order) and summary.json (fsdvln.eval_shard/1), which `eval merge` reads back.
EvalReport writeShard(const std::string& staging, const std::filesystem::path& out,
                      const Provenance& p, const cluster::Shard& shard,
                      const std::vector<const Result*>& results);

// The indices of `episodes` a shard holds: i with i % count == index.
std::vector<long long> shardIndices(long long episodes, const cluster::Shard& shard);
// "the episodes i < 20 with i % 3 == 1" (for messages).
std::string shardWords(long long episodes, const cluster::Shard& shard);

// "SR 31.1 % [27.0 %, 35.5 %], OSR ..., collisions 4.0 %" (the report line's figures).
std::string figures(const EvalReport& report);

// One line of a JSON-lines file, a parse error naming FILE:LINE:COL.
json::Json parseJsonLine(const std::string& content, const std::string& file, int line);

// An output folder's absolute, normal path, without a trailing '/'.
std::filesystem::path absoluteFolder(const std::string& path);
// A path as a file in `folder` names it (DESIGN.md: paths inside a file are relative to it).
std::string relativeTo(const std::filesystem::path& folder, const std::string& path);

}  // namespace fsd::agent::eval::detail
