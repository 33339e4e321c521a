#include "instructions/dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>

#include "core/bytes.h"
#include "core/cluster.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/staging.h"
#include "instructions/tokenizer.h"
#include "sim/episode_bytes.h"
#include "sim/simulator_json.h"
#include "worlds/world_json.h"

namespace fsd::instructions {

namespace fs = std::filesystem;
using json::Json;

namespace {

struct WorldEntry {
  std::string source;  // as given
  std::string file;    // relative to the data set: worlds/NAME.json
  std::string bytes;   // as read, once: the copy is what was loaded, even from a pipe
  worlds::World world;
  bool unseen = false;
  long long episodes = 0;
};

struct Job {
  int split = 0;
  int world = 0;
  long long index_in_split = 0;
};

long long roundCount(double x) {
  return static_cast<long long>(std::llround(x));
}

Json plannerJson(const EpisodeConfig& e) {
  const PlannerConfig& p = e.planner;
  return Json{{"lattice", {{"forward_m", 3}, {"headings", 12}, {"vertical_m", 3}}},
              {"min_altitude_m", p.min_altitude_m},
              {"max_altitude_m", p.max_altitude_m},
              {"clearance_margin_m", p.clearance_margin_m},
              {"goal_tolerance_m", p.goal_tolerance_m},
              {"max_expanded", p.max_expanded},
              {"heuristic_weight", p.heuristic_weight},
              {"turn_start_cost", p.turn_start_cost},
              {"turn_step_cost", p.turn_step_cost},
              {"vertical_cost", p.vertical_cost}};
}

Json episodeJson(const EpisodeConfig& e) {
  return Json{{"min_path_m", e.min_path_m},
              {"max_path_m", e.max_path_m},
              {"min_start_goal_m", e.min_start_goal_m},
              {"max_start_goal_m", e.max_start_goal_m},
              {"min_actions", e.min_actions},
              {"ground_start_fraction", e.ground_start_fraction},
              {"straight_keep_fraction", e.straight_keep_fraction},
              {"goal_min_gap_m", e.goal_min_gap_m},
              {"goal_max_gap_m", e.goal_max_gap_m},
              {"landmark_target_fraction", e.landmark_target_fraction},
              {"goal_radius_m", e.goal_radius_m},
              {"max_steps", e.max_steps},
              {"attempts", e.attempts},
              {"unique_radius_m", e.landmarks.unique_radius_m}};
}

void add(BuildCounters& a, const BuildCounters& b) {
  a.attempts += b.attempts;
  a.no_goal += b.no_goal;
  a.no_start += b.no_start;
  a.no_path += b.no_path;
  a.bad_length += b.bad_length;
  a.straight += b.straight;
  a.replay += b.replay;
  a.expanded += b.expanded;
}

std::string episodeId(const Job& job) {
  char id[64];
  std::snprintf(id, sizeof id, "%s_%06lld", kSplitNames[job.split], job.index_in_split);
  return id;
}

void putCounters(ByteWriter& out, const BuildCounters& c) {
  out.put(c.attempts).put(c.no_goal).put(c.no_start).put(c.no_path).put(c.bad_length);
  out.put(c.straight).put(c.replay).put(c.expanded);
}

BuildCounters getCounters(ByteReader& in) {
  BuildCounters c;
  for (long long* v : {&c.attempts, &c.no_goal, &c.no_start, &c.no_path, &c.bad_length, &c.straight,
                       &c.replay, &c.expanded})
    *v = in.get<long long>();
  return c;
}

// Rank 0: the episodes gathered (their bytes, freed as they are read), the folder written.
void writeDataset(const DatasetConfig& config, StagingFolder& out,
                  const std::vector<WorldEntry>& worlds, const long long counts[3],
                  std::vector<std::string>& results, const std::string& style,
                  DatasetSummary& summary) {
  const fs::path staging(out.staging());
  const long long n = config.episodes;
  std::vector<sim::Episode> episodes;
  episodes.reserve(results.size());
  for (std::string& r : results) {
    ByteReader in(r);
    add(summary.counters, getCounters(in));
    episodes.push_back(sim::getEpisode(in));
    std::string().swap(r);  // one copy of the data set in memory at a time
  }

  std::error_code ec;
  fs::create_directories(staging / "worlds", ec);
  if (ec) throw Error(config.out + ": cannot write: " + ec.message());
  for (const WorldEntry& w : worlds) {
    writeFileAtomic((staging / w.file).string(), w.bytes);
  }
  std::vector<std::string> train_texts;
  std::size_t k = 0;
  for (int s = 0; s < 3; ++s) {
    std::vector<sim::Episode> split;
    split.reserve(static_cast<std::size_t>(counts[s]));
    for (long long j = 0; j < counts[s]; ++j, ++k) {
      split.push_back(std::move(episodes[k]));
      if (s == 0) train_texts.push_back(split.back().instruction);
    }
    sim::saveEpisodes(split, (staging / (std::string(kSplitNames[s]) + ".jsonl")).string());
  }
  const Tokenizer vocab = Tokenizer::build(train_texts);
  vocab.save((staging / "vocab.json").string());
  summary.vocab_size = vocab.size();

  Json manifest;
  manifest["schema"] = kManifestSchema;
  manifest["tool"] = kDatasetTool;
  manifest["seed"] = config.seed;
  manifest["episodes"] = n;
  manifest["unseen_style"] = style;
  manifest["fractions"] = {{"val_seen", config.val_seen_fraction},
                           {"val_unseen", config.val_unseen_fraction}};
  Json splits = Json::object();
  for (int s = 0; s < 3; ++s) {
    Json ws = Json::array();
    for (const WorldEntry& w : worlds) {
      if (w.unseen == (s == 2)) ws.push_back(w.file);
    }
    splits[kSplitNames[s]] = {
        {"file", std::string(kSplitNames[s]) + ".jsonl"}, {"episodes", counts[s]}, {"worlds", ws}};
  }
  manifest["splits"] = splits;
  Json wl = Json::array();
  for (const WorldEntry& w : worlds) {
    wl.push_back({{"file", w.file},
                  {"name", w.world.name},
                  {"style", w.world.style ? std::string(worlds::toString(*w.world.style))
                                          : std::string("none")},
                  {"role", w.unseen ? "val_unseen" : "train+val_seen"},
                  {"buildings", w.world.buildings.size()},
                  {"episodes", w.episodes}});
  }
  manifest["worlds"] = wl;
  manifest["simulator"] = sim::toJson(config.simulator);
  manifest["planner"] = plannerJson(config.episode);
  manifest["episode"] = episodeJson(config.episode);
  manifest["vocab"] = {{"file", "vocab.json"}, {"size", vocab.size()}, {"built_from", "train"}};
  const BuildCounters& c = summary.counters;
  manifest["attempts"] = {{"total", c.attempts},        {"no_goal", c.no_goal},
                          {"no_start", c.no_start},     {"no_path", c.no_path},
                          {"bad_length", c.bad_length}, {"straight_redrawn", c.straight},
                          {"replay_failed", c.replay},  {"expanded_nodes", c.expanded}};
  writeFileAtomic((staging / "manifest.json").string(), json::dumpReadable(manifest));
  out.commit();
}

}  // namespace

std::string worldFileName(const std::string& source, std::vector<std::string>& taken) {
  const fs::path p(source);
  std::string name = p.filename().string();
  for (int k = 2; std::find(taken.begin(), taken.end(), name) != taken.end(); ++k) {
    name = p.stem().string() + "-" + std::to_string(k) + p.extension().string();
  }
  taken.push_back(name);
  return "worlds/" + name;
}

const FolderKind& datasetKind() {
  static const FolderKind kind{
      "a data set folder",
      "manifest.json",
      kManifestSchema,
      // stats.png: where docs/performance.md has `dataset stats --out` draw the figure.
      {"train.jsonl", "val_seen.jsonl", "val_unseen.jsonl", "vocab.json", "worlds/*", "stats.png"}};
  return kind;
}

DatasetSummary buildDataset(const DatasetConfig& config, const ProgressFn& progress) {
  DatasetSummary summary;
  if (config.worlds.empty()) throw Error("--worlds: expected at least one world file");
  if (config.episodes < 1) {
    throw Error("--episodes: expected a positive count, got " + std::to_string(config.episodes));
  }
  if (config.episodes > kMaxDatasetEpisodes) {
    throw Error("--episodes: expected at most " + std::to_string(kMaxDatasetEpisodes) +
                " episodes (the largest data set a build holds in memory and verify reads back), "
                "got " +
                std::to_string(config.episodes));
  }
  if (!(config.val_seen_fraction >= 0) || !(config.val_unseen_fraction >= 0) ||
      config.val_seen_fraction + config.val_unseen_fraction >= 1) {
    throw Error("split fractions: expected val_seen + val_unseen below 1");
  }
  // Under mpirun every rank reads the inputs (the same on each) and builds its share of the
  // episodes; rank 0 alone checks the --force rule, gathers the episodes and writes the folder.
  // A failure only some ranks meet is agreed (core/cluster.h), so every rank leaves with it.
  std::optional<StagingFolder> out;
  std::vector<WorldEntry> worlds;
  std::vector<int> seen, unseen;
  const std::string style(worlds::toString(config.unseen_style));
  const long long n = config.episodes;
  long long counts[3] = {0, 0, 0};
  std::vector<Job> jobs;
  std::exception_ptr early;
  try {
    // Checks the --force rule before any work.
    if (cluster::isRoot()) out.emplace(config.out, datasetKind(), config.force);
    std::vector<std::string> names;
    for (const std::string& path : config.worlds) {
      WorldEntry w;
      w.source = path;
      w.bytes = readTextFile(path);
      w.world = worlds::parseWorld(w.bytes, path);
      w.file = worldFileName(path, names);
      w.unseen = w.world.style && *w.world.style == config.unseen_style;
      worlds.push_back(std::move(w));
    }
    for (std::size_t i = 0; i < worlds.size(); ++i) {
      (worlds[i].unseen ? unseen : seen).push_back(static_cast<int>(i));
    }
    if (seen.empty()) {
      throw Error("--worlds: every world has the unseen style " + style +
                  ": none is left for training");
    }
    counts[2] = unseen.empty() ? 0 : roundCount(n * config.val_unseen_fraction);
    counts[1] = roundCount(n * config.val_seen_fraction);
    counts[0] = n - counts[1] - counts[2];
    if (counts[0] < 1) {
      throw Error("--episodes: expected enough episodes for a training split, got " +
                  std::to_string(n));
    }
  } catch (...) {
    early = std::current_exception();
  }
  cluster::agree(early);
  if (unseen.empty()) {
    summary.warnings.push_back("no world has the unseen style " + style + ": val_unseen is empty");
  }

  // Global index order: train, val_seen, val_unseen; within a split, contiguous blocks per
  // world, so that a thread keeps one simulator for many episodes.
  jobs.reserve(static_cast<std::size_t>(n));
  for (int s = 0; s < 3; ++s) {
    const std::vector<int>& pool = s == 2 ? unseen : seen;
    for (long long j = 0; j < counts[s]; ++j) {
      const int w =
          pool[static_cast<std::size_t>(j * static_cast<long long>(pool.size()) / counts[s])];
      jobs.push_back({s, w, j});
      ++worlds[static_cast<std::size_t>(w)].episodes;
    }
  }

  // Per thread, the simulator of the world it last worked in (one at a time keeps memory flat).
  // Episode i goes to rank i mod R (cluster::clusterEpisodes): each rank still meets the worlds
  // in blocks. An episode's result is its bytes and the counters of its attempts, summed at rank
  // 0 in index order (integers: the same totals for any split).
  struct Worker {
    int world = -1;
    std::unique_ptr<sim::Simulator> simulator;
    std::unique_ptr<EpisodeBuilder> builder;
  };
  ParallelOptions options;
  options.threads = std::max(1, config.threads);
  options.progress = progress;
  if (progress && cluster::distributed()) {
    // A rank sees its own share; rank 0's bar shows the job's estimate from it.
    options.progress = [&](long long done, long long share) {
      progress(share > 0 ? done * n / share : 0, n);
    };
  }
  std::vector<Worker> workers(static_cast<std::size_t>(options.threads));
  std::vector<long long> indices(static_cast<std::size_t>(n));
  for (long long i = 0; i < n; ++i) indices[static_cast<std::size_t>(i)] = i;
  std::vector<std::string> results = cluster::clusterEpisodes(
      indices, options,
      [&](int t, long long i) {
        Worker& w = workers[static_cast<std::size_t>(t)];
        const Job& job = jobs[static_cast<std::size_t>(i)];
        const WorldEntry& world = worlds[static_cast<std::size_t>(job.world)];
        if (job.world != w.world) {
          w.builder.reset();
          w.simulator.reset();
          w.simulator = std::make_unique<sim::Simulator>(world.world, config.simulator);
          w.builder = std::make_unique<EpisodeBuilder>(*w.simulator, config.episode);
          w.world = job.world;
        }
        BuildCounters counters;
        auto e = w.builder->build(mixSeed(config.seed, static_cast<std::uint64_t>(i)), &counters);
        if (!e) {
          throw Error(world.source + ": no episode found in " +
                      std::to_string(config.episode.attempts) +
                      " attempts (too few landmarks, streets or free space?)");
        }
        e->episode_id = episodeId(job);
        e->split = kSplitNames[job.split];
        e->world = world.file;
        ByteWriter bytes;
        putCounters(bytes, counters);
        sim::putEpisode(bytes, *e);
        return bytes.take();
      },
      [&](long long i) {
        return "episode " + std::to_string(i) + " (" + episodeId(jobs[std::size_t(i)]) + ")";
      });
  workers.clear();  // their simulators, before rank 0 holds the data set twice
  if (progress) progress(n, n);

  // Only rank 0 writes; a failure there is agreed too, so the other ranks leave with it.
  std::exception_ptr late;
  if (cluster::isRoot()) {
    try {
      writeDataset(config, *out, worlds, counts, results, style, summary);
    } catch (...) {
      late = std::current_exception();
    }
  }
  cluster::agree(late);
  // Every rank returns the same summary.
  ByteWriter told;
  told.put<std::uint64_t>(summary.vocab_size);
  putCounters(told, summary.counters);
  const std::string heard = cluster::broadcast(told.bytes());
  ByteReader back(heard);
  summary.vocab_size = back.get<std::uint64_t>();
  summary.counters = getCounters(back);
  for (int s = 0; s < 3; ++s) summary.counts[s] = counts[s];
  return summary;
}

}  // namespace fsd::instructions
