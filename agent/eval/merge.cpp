#include "agent/eval/merge.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <optional>

#include "agent/eval/detail/eval_files.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "core/staging.h"
#include "core/text.h"

namespace fsd::agent::eval {

namespace fs = std::filesystem;
using detail::Result;
using json::Json;

namespace {

// One shard folder, read and checked on its own.
struct ShardFolder {
  std::string dir;   // as given
  std::string file;  // DIR/summary.json, for messages
  Json summary;
  cluster::Shard shard;
  long long episodes = 0;
  std::vector<long long> indices;
  detail::Provenance provenance;
};

// What every shard of one evaluation states alike: whatever changes a result or the merged
// summary. Paths may differ (shards run elsewhere); what they point at may not (the hashes).
const char* const kSame[] = {
    "/shard/count",           "/policy",     "/model/sha256", "/data/sha256",
    "/data/episodes_in_file", "/episodes",   "/seed",         "/blank_frames",
    "/sample_steps",          "/convention", "/mode",         "/dumps"};

std::string inside(const std::string& dir, const std::string& name) {
  return (fs::path(dir) / name).string();
}

// A path a shard's summary names (relative to the shard folder) as an absolute one.
std::string resolved(const std::string& dir, const std::string& file) {
  return (detail::absoluteFolder(dir) / file).lexically_normal().string();
}

ShardFolder readShard(const std::string& dir) {
  ShardFolder s;
  s.dir = dir;
  s.file = inside(dir, "summary.json");
  s.summary = json::parse(readTextFile(s.file), s.file);
  json::ObjectReader r(s.file, s.summary, "");
  if (r.string("schema") != kShardSchema) {
    r.failAt("schema", "\"" + std::string(kShardSchema) + "\" (the summary of eval --shard I/N)");
  }
  json::ObjectReader sr(s.file, r.require("shard", "an object"), "/shard");
  s.shard.count = static_cast<int>(sr.integer("count", 1, 999999));
  s.shard.index = static_cast<int>(sr.integer("index", 0, s.shard.count - 1));
  sr.finish();
  s.episodes = r.integer("episodes", 1, 1000000000000LL);
  s.indices = detail::shardIndices(s.episodes, s.shard);
  const long long own = static_cast<long long>(s.indices.size());
  if (r.integer("shard_episodes", 0, 1000000000000LL) != own) {
    r.failAt("shard_episodes",
             std::to_string(own) + " (" + detail::shardWords(s.episodes, s.shard) + ")");
  }

  detail::Provenance& p = s.provenance;
  p.policy = r.string("policy");
  const Json& model = r.require("model", "an object or null");
  if (!model.is_null()) {
    json::ObjectReader mr(s.file, model, "/model");
    p.model = resolved(dir, mr.string("file"));
    p.model_sha256 = mr.string("sha256");
    mr.finish();
  }
  json::ObjectReader dr(s.file, r.require("data", "an object"), "/data");
  p.data = resolved(dir, dr.string("file"));
  p.data_sha256 = dr.string("sha256");
  p.episodes_in_file = dr.integer("episodes_in_file", s.episodes, 1000000000000LL);
  dr.finish();
  p.episodes = s.episodes;
  const Json& seed = r.require("seed", "an integer from 0 to 2^64 - 1");
  if (!seed.is_number_unsigned() && !(seed.is_number_integer() && seed.get<long long>() >= 0)) {
    r.failAt("seed", "an integer from 0 to 2^64 - 1");
  }
  p.seed = seed.get<std::uint64_t>();
  const Json& blank = r.require("blank_frames", "true or false");
  if (!blank.is_boolean()) r.failAt("blank_frames", "true or false");
  p.blank_frames = blank.get<bool>();
  p.sample_steps = static_cast<int>(r.integer("sample_steps", 0, 1000));
  const std::string convention = r.string("convention");
  try {
    p.convention = sim::requireConvention(convention);
  } catch (const Error&) {
    r.failAt("convention", "a metrics convention");
  }
  if (const Json* mode = r.get("mode")) {
    if (!mode->is_object()) r.failAt("mode", "an object");
    p.mode = *mode;
  }
  p.dumps = r.optionalInteger("dumps", 1, s.episodes).value_or(0);
  r.finish();
  return s;
}

// `value` as a message shows it: compact JSON, or "none" for a field that is not there.
std::string shown(const Json& doc, const char* pointer) {
  const Json::json_pointer ptr(pointer);
  return doc.contains(ptr) ? printable(doc.at(ptr).dump(), 120) : std::string("none");
}

// A shard's lines of `name` (episodes.jsonl or timing.jsonl): exactly one per episode it holds,
// in index order.
std::vector<Json> shardLines(const ShardFolder& s, const std::string& name) {
  const std::string file = inside(s.dir, name);
  const std::string text = readTextFile(file);
  std::vector<std::string> lines;
  for (std::size_t begin = 0; begin < text.size();) {
    const std::size_t end = std::min(text.find('\n', begin), text.size());
    lines.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  if (lines.size() != s.indices.size()) {
    throw Error(file + ": expected " + std::to_string(s.indices.size()) + " lines (" +
                detail::shardWords(s.episodes, s.shard) + "), got " + std::to_string(lines.size()));
  }
  std::vector<Json> out;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const int number = static_cast<int>(k) + 1;
    const std::string source = file + ":" + std::to_string(number);
    Json line = detail::parseJsonLine(lines[k], file, number);
    json::ObjectReader r(source, line, "");
    const long long want = s.indices[k];
    if (r.integer("index", 0, s.episodes - 1) != want) {
      r.failAt("index", std::to_string(want) + " (" + detail::shardWords(s.episodes, s.shard) +
                            ", in order)");
    }
    out.push_back(std::move(line));
  }
  return out;
}

std::string dumpName(long long index) {
  return "dumps/" + fsd::format("%05lld", index);
}

}  // namespace

EvalReport mergeShards(const MergeConfig& config) {
  if (config.shards.empty()) throw Error("merge: expected at least one shard folder, got none");

  // Every shard's summary, each checked against the first given.
  std::vector<ShardFolder> shards;
  for (const std::string& dir : config.shards) {
    shards.push_back(readShard(dir));
    const ShardFolder& first = shards.front();
    const ShardFolder& s = shards.back();
    for (const char* pointer : kSame) {
      const Json::json_pointer ptr(pointer);
      const bool here = s.summary.contains(ptr), there = first.summary.contains(ptr);
      if (here == there && (!here || s.summary.at(ptr) == first.summary.at(ptr))) continue;
      throw Error(s.file + ": " + pointer + ": expected " + shown(first.summary, pointer) +
                  " (as in " + first.file + "), got " + shown(s.summary, pointer) +
                  ": not a shard of the same evaluation");
    }
  }
  // Each shard of the count exactly once.
  const int count = shards.front().shard.count;
  std::map<int, const ShardFolder*> byIndex;
  for (const ShardFolder& s : shards) {
    const auto [it, fresh] = byIndex.emplace(s.shard.index, &s);
    if (!fresh) {
      throw Error(s.dir + ": shard " + cluster::shardText(s.shard) + " given twice (also " +
                  it->second->dir + ")");
    }
  }
  for (int i = 0; i < count; ++i) {
    if (byIndex.count(i)) continue;
    std::string given;
    for (const auto& [index, s] : byIndex) {
      given += (given.empty() ? "" : ", ") + cluster::shardText(s->shard) + " in " + s->dir;
    }
    throw Error("shard " + cluster::shardText({i, count}) +
                " missing (given: " + printable(given, 300) + ")");
  }

  // Every episode's line and timing, from the shard that holds it; the run dumps it names.
  const ShardFolder& zero = *byIndex.at(0);
  const detail::Provenance& provenance = zero.provenance;
  const long long episodes = zero.episodes;
  std::vector<std::optional<Result>> results(static_cast<std::size_t>(episodes));
  std::vector<std::pair<std::string, long long>> dumps;  // source folder, episode
  for (const auto& [index, s] : byIndex) {
    std::vector<Json> lines = shardLines(*s, "episodes.jsonl");
    std::vector<Json> timings = shardLines(*s, "timing.jsonl");
    for (std::size_t k = 0; k < lines.size(); ++k) {
      const long long i = s->indices[k];
      const std::string source = inside(s->dir, "episodes.jsonl") + ":" + std::to_string(k + 1);
      results[static_cast<std::size_t>(i)] =
          detail::resultFrom(source, std::move(lines[k]), std::move(timings[k]), "");
      if (i < provenance.dumps) {
        const std::string dump = inside(s->dir, dumpName(i));
        if (!fs::is_directory(dump)) {
          throw Error(dump + ": expected the run dump of episode " + std::to_string(i) + " (" +
                      s->file + " says the first " + std::to_string(provenance.dumps) +
                      " episodes have one), got nothing");
        }
        dumps.emplace_back(dump, i);
      }
    }
  }

  StagingFolder folder(config.out, evaluationKind(), config.force);
  for (const auto& [source, index] : dumps) {
    const fs::path target = fs::path(folder.staging()) / dumpName(index);
    fs::create_directories(target.parent_path());
    fs::copy(source, target, fs::copy_options::recursive);
  }
  std::vector<const Result*> all;
  for (const std::optional<Result>& r : results) all.push_back(&*r);
  EvalReport report = detail::writeEvaluation(folder.staging(), detail::absoluteFolder(config.out),
                                              provenance, all);
  folder.commit();
  report.summary = std::to_string(episodes) + " episodes from " + std::to_string(count) +
                   (count == 1 ? " shard, " : " shards, ") + detail::figures(report) +
                   "; results in " + config.out;
  return report;
}

}  // namespace fsd::agent::eval
