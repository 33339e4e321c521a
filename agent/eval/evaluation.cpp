#include "agent/eval/evaluation.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "agent/eval/blank_frames.h"
#include "agent/eval/detail/eval_files.h"
#include "agent/model/fsd_model.h"
#include "agent/runtime/episode_runner.h"
#include "agent/runtime/policy.h"
#include "agent/runtime/run_recorder.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/sha256.h"
#include "core/table.h"
#include "core/text.h"
#include "sim/metrics_json.h"
#include "sim/step_record.h"
#include "worlds/world_json.h"

namespace fsd::agent::eval {

namespace fs = std::filesystem;
using json::Json;

namespace {

using detail::absoluteFolder;
using detail::Result;

std::string errnoText() {
  return std::strerror(errno);
}

// The journal of finished episodes: a header line naming the arguments (so that a run with other
// ones is refused instead of mixing results), then one line per episode, appended with one
// write(2) each as episodes finish, so that a killed run loses at most the line being written.
// Locked while a run holds it, so that two runs never append to one journal.
class Journal {
 public:
  // `member(index)`: whether the run flies that episode (all of them, or a shard's).
  Journal(std::string path, const std::string& out, const Json& header, bool force, long long count,
          std::function<bool(long long)> member)
      : path_(std::move(path)), member_(std::move(member)) {
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd_ < 0) throw Error(path_ + ": cannot write: " + errnoText());
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      throw Error(out + ": another evaluation is running into it (" + path_ + " is locked)");
    }
    try {
      load(out, header, force, count);
    } catch (...) {
      ::close(fd_);
      throw;
    }
  }
  ~Journal() {
    if (fd_ >= 0) ::close(fd_);
  }
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  // The episodes an earlier run finished, by index.
  std::map<long long, Result>& finished() { return finished_; }

  void append(const std::string& line) {
    std::size_t written = 0;
    while (written < line.size()) {
      const ssize_t n = ::write(fd_, line.data() + written, line.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw Error(path_ + ": cannot write: " + errnoText());
      written += static_cast<std::size_t>(n);
    }
    appended_ = true;
  }
  bool appended() const { return appended_ || !finished_.empty(); }

  // The evaluation is in place: the journal has served.
  void remove() {
    ::unlink(path_.c_str());
    ::close(fd_);
    fd_ = -1;
  }

 private:
  void restart(const Json& header) {
    finished_.clear();
    if (::ftruncate(fd_, 0) != 0) throw Error(path_ + ": cannot write: " + errnoText());
    append(header.dump() + "\n");
    appended_ = false;
  }

  void load(const std::string& out, const Json& header, bool force, long long count) {
    const std::string text = readTextFile(path_);
    // A last line without its newline is the one a killed run was writing: dropped.
    const std::size_t complete = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
    if (force || complete == 0) return restart(header);
    std::size_t begin = text.find('\n') + 1;
    const Json head = parseLine(text.substr(0, begin - 1), path_, 1);
    if (head != header) {
      std::string differs;
      if (head.is_object()) {
        for (const auto& [key, value] : header.items()) {
          if (!head.contains(key) || head[key] != value) {
            differs = key + " " + (head.contains(key) ? head[key].dump() : "missing") + " there, " +
                      value.dump() + " now";
            break;
          }
        }
      }
      if (differs.empty()) differs = "another kind of journal";
      throw Error(out + ": an unfinished evaluation with other arguments is there (" +
                  printable(differs, 300) + ", in " + path_ +
                  "): run it again with its arguments to finish it, or use --force to start over");
    }
    for (int line = 2; begin < complete; ++line) {
      const std::size_t end = text.find('\n', begin);
      const std::string source = path_ + ":" + std::to_string(line);
      const Json entry = parseLine(text.substr(begin, end - begin), path_, line);
      begin = end + 1;
      json::ObjectReader r(source, entry, "");
      const long long index = r.integer("index", 0, count - 1);
      if (finished_.count(index)) r.failAt("index", "each episode once");
      if (!member_(index)) r.failAt("index", "an episode of this run's shard");
      const Json& episode = r.require("episode", "an object");
      const Json& timing = r.require("timing", "an object");
      if (!timing.is_object()) r.failAt("timing", "an object");
      finished_.emplace(index, detail::resultFrom(source, episode, timing));
    }
    if (complete < text.size() && ::ftruncate(fd_, static_cast<off_t>(complete)) != 0) {
      throw Error(path_ + ": cannot write: " + errnoText());
    }
  }

  static Json parseLine(const std::string& content, const std::string& label, int line) {
    try {
      return detail::parseJsonLine(content, label, line);
    } catch (const Error& err) {
      throw Error(std::string(err.what()) + " (use --force to start over)");
    }
  }

  std::string path_;
  std::function<bool(long long)> member_;
  int fd_ = -1;
  std::map<long long, Result> finished_;
  bool appended_ = false;
};

}  // namespace

const FolderKind& evaluationKind() {
  static const FolderKind kind = [] {
    FolderKind k{"an evaluation",
                 "summary.json",
                 kSummarySchema,
                 {"episodes.jsonl", "summary.md", "timing.jsonl"}};
    // --dumps: a run dump per dumped episode, whatever a run dump holds.
    k.contents.push_back("dumps/*/trajectory.json");
    for (const std::string& c : runDumpKind().contents) k.contents.push_back("dumps/*/" + c);
    return k;
  }();
  return kind;
}

const FolderKind& evaluationShardKind() {
  static const FolderKind kind = [] {
    FolderKind k{"a shard of an evaluation",
                 "summary.json",
                 kShardSchema,
                 {"episodes.jsonl", "timing.jsonl"}};
    for (const std::string& c : evaluationKind().contents) {
      if (c.rfind("dumps/", 0) == 0) k.contents.push_back(c);
    }
    return k;
  }();
  return kind;
}

Interval wilsonInterval(long long successes, long long n, double z) {
  if (n <= 0 || successes < 0 || successes > n) {
    throw std::invalid_argument("wilsonInterval: expected 0 <= successes <= n, n > 0");
  }
  const double nn = static_cast<double>(n), p = static_cast<double>(successes) / nn;
  const double z2 = z * z, denom = 1 + z2 / nn;
  const double centre = (p + z2 / (2 * nn)) / denom;
  const double half = z / denom * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn));
  // At 0 or n successes one end is exactly 0 or 1, which rounding would miss by an ulp or two.
  return {successes == 0 ? 0.0 : centre - half, successes == n ? 1.0 : centre + half};
}

std::string journalPath(const std::string& out) {
  const fs::path target = absoluteFolder(out);
  return (target.parent_path() / ("." + target.filename().string() + ".eval-journal.jsonl"))
      .string();
}

namespace {

// Everything a run needs that the checks produce, the same on every rank.
struct Plan {
  std::vector<sim::Episode> episodes;
  long long count = 0;             // after --limit
  std::vector<long long> indices;  // the ones this run flies: all, or a shard's
  PolicyOptions base;              // the model, loaded once, shared by every episode's policy
  bool oracle = false;
  bool dual = false;  // through the dual-system runtime (fsd, blind)
  DualSystemConfig dualConfig;
  std::map<std::string, worlds::World> worldFiles;
  detail::Provenance provenance;
  Json header;  // the journal's

  PolicyOptions optionsFor(long long index, std::uint64_t seed) const {
    PolicyOptions o = base;
    o.seed = mixSeed(seed, static_cast<std::uint64_t>(index));
    // The oracle is the one policy handed the reference (its job is to replay it).
    if (oracle) {
      const sim::Episode& e = episodes[static_cast<std::size_t>(index)];
      o.reference_actions = e.reference_actions;
      o.episode_id = e.episode_id;
    }
    return o;
  }
  // How errors name an episode: "episode 4 (val_seen_000004)".
  std::string nameOf(long long index) const {
    return "episode " + std::to_string(index) + " (" +
           printable(episodes[static_cast<std::size_t>(index)].episode_id, 100) + ")";
  }
};

// The checks, before anything is written; throws their one-line error.
Plan makePlan(const EvalConfig& config) {
  if (config.threads < 1) {
    throw Error("threads: expected at least 1, got " + std::to_string(config.threads));
  }
  if (config.dumps < 0) {
    throw Error("dumps: expected 0 or more episodes, got " + std::to_string(config.dumps));
  }
  if (config.limit && *config.limit < 1) {
    throw Error("limit: expected at least 1 episode, got " + std::to_string(*config.limit));
  }
  if (config.shard) {
    if (config.shard->count < 1 || config.shard->index < 0 ||
        config.shard->index >= config.shard->count) {
      throw Error("shard: expected I/N with 0 <= I < N, got " + cluster::shardText(*config.shard));
    }
    if (cluster::distributed()) {
      throw Error("shard: a shard runs as one process; under mpirun the " +
                  std::to_string(cluster::size()) +
                  " ranks split the episodes already (use --shard or mpirun, not both)");
    }
  }
  Plan plan;
  plan.episodes = sim::loadEpisodes(config.data);
  const auto& episodes = plan.episodes;
  if (episodes.empty()) throw Error(config.data + ": expected at least one episode, got none");
  plan.count = std::min<long long>(config.limit.value_or(static_cast<long long>(episodes.size())),
                                   static_cast<long long>(episodes.size()));
  const long long count = plan.count;
  if (config.shard) {
    plan.indices = detail::shardIndices(count, *config.shard);
  } else {
    for (long long i = 0; i < count; ++i) plan.indices.push_back(i);
  }

  // The policy's inputs, checked once here so that a bad one fails before anything is written:
  // the model (loaded once, shared by every episode's policy) and the data set's vocabulary.
  plan.base.model_path = config.model;
  plan.base.sample_steps = config.sample_steps;
  preparePolicy(config.policy, plan.base);
  const std::string vocab = (fs::path(config.data).parent_path() / "vocab.json").string();
  if (fs::exists(vocab)) plan.base.dataset_vocab_path = vocab;
  plan.oracle = config.policy == "oracle";
  makePolicy(config.policy, plan.optionsFor(0, config.seed));
  // fsd flies through the dual-system runtime (lockstep unless told otherwise).
  // blind is fsd with every frame blanked, through the same runtime.
  const bool blind = config.policy == "blind";
  plan.dual = config.policy == "fsd" || blind;
  DualSystemConfig& dualConfig = plan.dualConfig;
  dualConfig = config.dual.value_or(DualSystemConfig{});
  if (!plan.dual && config.dual && config.dual->mode != DualMode::Lockstep)
    throw Error("mode: " + std::string(toString(config.dual->mode)) +
                " is the dual-system runtime's, for policy fsd; policy '" + config.policy +
                "' flies synchronously");
  dualConfig.sample_steps = config.sample_steps;
  dualConfig.blank_frames = config.blank_frames || blind;
  checkDualSystemConfig(dualConfig);

  // Every world once, read here so that a missing one fails before any work; each worker
  // copies the ones it meets into environments of its own.
  for (long long i = 0; i < count; ++i) {
    const std::string& path = episodes[static_cast<std::size_t>(i)].world_path;
    if (!plan.worldFiles.count(path)) plan.worldFiles.emplace(path, worlds::loadWorld(path));
  }

  detail::Provenance& p = plan.provenance;
  p.policy = config.policy;
  p.model = config.model.empty() ? "" : fs::absolute(config.model).lexically_normal().string();
  p.model_sha256 = config.model.empty() ? "" : sha256File(config.model);
  p.data = fs::absolute(config.data).lexically_normal().string();
  p.data_sha256 = sha256File(config.data);
  p.episodes_in_file = static_cast<long long>(episodes.size());
  p.episodes = count;
  p.seed = config.seed;
  p.blank_frames = config.blank_frames;
  p.sample_steps = config.sample_steps;
  p.convention = config.convention;
  // Only the dual-system runtime's runs have a mode (the files of other policies keep their
  // bytes).
  if (plan.dual) {
    Json m = Json::object();
    m["name"] = toString(dualConfig.mode);
    if (dualConfig.mode != DualMode::Lockstep) m["fresh"] = dualConfig.fresh;
    if (dualConfig.mode == DualMode::Virtual) {
      m["slow_ms"] = dualConfig.slow_ms;
      m["fast_pass_ms"] = dualConfig.fast_pass_ms;
    }
    if (dualConfig.mode == DualMode::Async) m["time_scale"] = dualConfig.time_scale;
    p.mode = m;
  }
  p.dumps = std::min(config.dumps, count);

  Json& header = plan.header;
  header["schema"] = kJournalSchema;
  header["data"] = p.data;
  header["data_sha256"] = p.data_sha256;
  header["policy"] = config.policy;
  header["model"] = config.model.empty() ? Json(nullptr) : Json(p.model);
  header["model_sha256"] = config.model.empty() ? Json(nullptr) : Json(p.model_sha256);
  header["episodes"] = count;
  header["seed"] = config.seed;
  header["blank_frames"] = config.blank_frames;
  header["sample_steps"] = config.sample_steps;
  header["convention"] = sim::toString(config.convention);
  if (plan.dual) header["mode"] = p.mode;
  // Only a shard's journal names it (an unsharded one keeps its header).
  if (config.shard) header["shard"] = cluster::shardText(*config.shard);
  return plan;
}

// A round of a distributed run takes about this long (rank 0 sizes the next from the last),
// with at least kMinRoundPerWorker and at most kMaxRoundPerWorker episodes per worker thread.
constexpr double kRoundSeconds = 2.0;
constexpr long long kMinRoundPerWorker = 4;
constexpr long long kMaxRoundPerWorker = 256;

// Which rank flies each job of a round: the dumped episodes on rank 0 (it alone writes the
// folder), every other job on the rank with the fewest so far (the lowest of those): without
// dumps, job k on rank k % R.
std::vector<int> ownersOf(const std::vector<long long>& jobs, long long dumps, int ranks) {
  std::vector<int> owners(jobs.size(), 0);
  std::vector<long long> load(static_cast<std::size_t>(ranks), 0);
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    if (jobs[k] < dumps) ++load[0];
  }
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    if (jobs[k] < dumps) continue;
    int best = 0;
    for (int r = 1; r < ranks; ++r) {
      if (load[std::size_t(r)] < load[std::size_t(best)]) best = r;
    }
    owners[k] = best;
    ++load[std::size_t(best)];
  }
  return owners;
}

}  // namespace

EvalReport evaluate(const EvalConfig& config,
                    const std::function<void(const EvalProgress&)>& progress) {
  const bool root = cluster::isRoot();
  const bool distributed = cluster::distributed();
  const int ranks = cluster::size();

  // 1. The checks, on every rank (the same inputs: the same verdict) and agreed, so that a rank
  // that sees something else (a file missing on its node) fails the job rather than hangs it.
  // Not distributed, agree() rethrows the error itself.
  std::optional<Plan> planned;
  std::exception_ptr error;
  try {
    planned.emplace(makePlan(config));
  } catch (...) {
    error = std::current_exception();
  }
  cluster::agree(error);
  const Plan& plan = *planned;
  const std::vector<sim::Episode>& episodes = plan.episodes;
  const long long count = plan.count;
  const bool dual = plan.dual;
  const DualSystemConfig& dualConfig = plan.dualConfig;

  // 2. The output folder and the journal: rank 0's alone (the other ranks never touch them).
  std::optional<StagingFolder> folder;
  std::optional<Journal> journal;
  if (root) {
    try {
      folder.emplace(config.out, config.shard ? evaluationShardKind() : evaluationKind(),
                     config.force);
      std::vector<char> member(static_cast<std::size_t>(count), 0);
      for (long long i : plan.indices) member[std::size_t(i)] = 1;
      journal.emplace(journalPath(config.out), config.out, plan.header, config.force, count,
                      [member](long long i) { return member[std::size_t(i)] != 0; });
    } catch (...) {
      error = std::current_exception();
    }
  }
  cluster::agree(error);
  // A run that fails before it finished any episode leaves no journal behind.
  struct Cleanup {
    std::optional<Journal>& journal;
    bool done = false;
    ~Cleanup() {
      if (!done && journal && !journal->appended()) journal->remove();
    }
  } cleanup{journal};

  // What the journal holds, told to every rank: '1' for an episode an earlier run finished.
  std::vector<std::optional<Result>> results(static_cast<std::size_t>(count));
  long long successes = 0;
  std::string journaledFlags(static_cast<std::size_t>(count), '0');
  if (root) {
    for (auto& [index, result] : journal->finished()) {
      successes += result.metrics.success;
      journaledFlags[static_cast<std::size_t>(index)] = '1';
      results[static_cast<std::size_t>(index)] = std::move(result);
    }
  }
  journaledFlags = cluster::broadcast(journaledFlags);
  auto journaled = [&](long long i) { return journaledFlags[static_cast<std::size_t>(i)] == '1'; };

  std::vector<long long> pending;
  long long redumps = 0;  // journaled episodes flown again for their dumps only
  for (long long i : plan.indices) {
    if (!journaled(i)) {
      pending.push_back(i);
    } else if (i < config.dumps) {
      pending.push_back(i);
      ++redumps;
    }
  }
  const long long total = static_cast<long long>(plan.indices.size());
  const long long resumed = total - static_cast<long long>(pending.size()) + redumps;
  const fs::path dumpsDir = root ? fs::path(folder->staging()) / "dumps" : fs::path();
  if (root && config.dumps > 0) fs::create_directories(dumpsDir);

  std::mutex mutex;  // the journal and the results
  // What rank 0 knows is done: its own episodes as they finish, the others' at each round's end.
  std::atomic<long long> doneNow{0}, successCount{successes};
  auto report = [&] {
    if (!progress || !root) return;
    EvalProgress p;
    p.total = total;
    p.resumed = resumed;
    p.done = resumed + doneNow;
    p.successes = successCount;
    progress(p);
  };
  // Rank 0: an episode's entry into the journal and the results.
  const std::string journalFile = journalPath(config.out);
  auto keep = [&](long long index, const std::string& text, Result result) {
    std::lock_guard<std::mutex> lock(mutex);
    journal->append(text);
    successCount += result.metrics.success;
    results[static_cast<std::size_t>(index)] = std::move(result);
    ++doneNow;
  };

  // One episode, on a worker of this rank: its journal entry's text ("" for an episode flown
  // again for its dump only). Rank 0 journals its own at once.
  const int threads =
      static_cast<int>(std::max<long long>(1, std::min<long long>(config.threads, pending.size())));
  // Per worker: one environment per world, made on the worker's thread and kept for the run:
  // the rounds run on one WorkerPool, whose worker w is the same thread in every round, so a GL
  // context stays on the thread that made it, and is destroyed there (worker_done).
  std::vector<std::map<std::string, std::unique_ptr<Environment>>> environments(
      static_cast<std::size_t>(threads));
  auto fly = [&](int worker, long long index) -> std::string {
    const sim::Episode& episode = episodes[static_cast<std::size_t>(index)];
    auto& mine = environments[static_cast<std::size_t>(worker)];
    std::unique_ptr<Environment>& env = mine[episode.world_path];
    if (!env) {
      env =
          std::make_unique<Environment>(plan.worldFiles.at(episode.world_path), config.environment);
    }
    const sim::ResolvedEpisode run = sim::resolveEpisode(episode, {});
    std::unique_ptr<Policy> policy;
    std::optional<RunRecorder> recorder;
    if (index < config.dumps) {
      if (!root) throw std::logic_error("evaluate: a dumped episode away from rank 0");
      RecorderConfig rc;
      rc.convention = config.convention;
      rc.depth_max_range_m = config.environment.camera.max_range;
      recorder.emplace((dumpsDir / fsd::format("%05lld", index)).string(), rc);
    }
    const RunNeeds needs = recorder ? recorder->needs() : RunNeeds{};
    std::function<void(const StepView&)> onStep;
    if (recorder) onStep = [&](const StepView& v) { recorder->onStep(v); };
    const auto t0 = std::chrono::steady_clock::now();
    RunResult flown;
    if (dual) {
      DualSystemConfig dc = dualConfig;
      dc.seed = mixSeed(config.seed, static_cast<std::uint64_t>(index));
      flown = runDualSystem(*env, plan.base.model, run, dc, needs, onStep);
    } else {
      policy = makePolicy(config.policy, plan.optionsFor(index, config.seed));
      if (config.blank_frames) {
        policy = std::make_unique<BlankFramesPolicy>(std::move(policy), config.environment.camera);
      }
      flown = runEpisode(*env, *policy, run, needs, onStep);
    }
    if (recorder) recorder->finish(flown, run, env->world());
    // Journaled by an earlier run: only its dump was missing.
    if (journaled(index)) return "";
    const double wallMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const auto input = sim::metricsInput(run);
    if (!input) throw std::logic_error("evaluate: an episode without a goal");
    const sim::EpisodeMetrics metrics = sim::computeMetrics(flown.steps, *input, config.convention);

    const long long steps = static_cast<long long>(flown.steps.size()) - 1;
    Json line;
    line["index"] = index;
    line["episode_id"] = episode.episode_id;
    line["world"] = episode.world;
    line["metrics"] = sim::metricsToJson(metrics);
    line["steps"] = steps;
    const char* reason = sim::toString(flown.reason);
    line["reason"] = reason ? Json(reason) : Json(nullptr);
    Json timing;
    timing["index"] = index;
    timing["episode_id"] = episode.episode_id;
    timing["wall_ms"] = sim::roundForFile(wallMs, 1e-3);
    timing["decisions"] = steps;
    if (dual) {
      // The run's own figures (deterministic in lockstep and virtual) in the episode line; the
      // measured ones, per action, in the timing line.
      double hover = 0, age = 0;
      long long stale = 0;
      for (const sim::StepRecord& r : flown.steps) {
        hover += r.hover_s.value_or(0);
        age += double(r.vlsf_age_steps.value_or(0));
        stale += r.vlsf_age_steps.value_or(0) > 0;
      }
      line["hover_s"] = sim::roundForFile(hover);
      line["vlsf_age_mean"] = sim::roundForFile(steps > 0 ? age / double(steps) : 0.0);
      line["stale_actions"] = stale;
      if (dualConfig.mode == DualMode::Virtual) {
        // The declared schedule's latency of each action: deterministic, so the episode's.
        Json declared = Json::array();
        for (std::size_t i = 1; i < flown.steps.size(); ++i)
          declared.push_back(sim::roundForFile(flown.steps[i].decision_ms.value_or(0), 1e-3));
        line["decision_ms_per_action"] = declared;
      }
      Json per = Json::array(), fastPer = Json::array(), slowPer = Json::array();
      double sum = 0;
      for (const StepTiming& t : flown.timing) {
        if (t.fast_ms) {
          fastPer.push_back(sim::roundForFile(*t.fast_ms, 1e-3));
          slowPer.push_back(sim::roundForFile(t.slow_ms.value_or(0), 1e-3));
        }
      }
      for (double ms : measuredDecisionMs(flown, dualConfig.mode)) {
        per.push_back(sim::roundForFile(ms, 1e-3));
        sum += ms;
      }
      timing["decision_ms"] = sim::roundForFile(sum, 1e-3);
      timing["decision_ms_per_action"] = per;
      // Per decision (a chunk's first action): the fast system's K passes, and the slow
      // system's encode of the newest frame before it.
      timing["fast_ms_per_decision"] = fastPer;
      timing["slow_ms_per_decision"] = slowPer;
    } else if (policy->timesDecisions()) {
      double sum = 0;
      for (const sim::StepRecord& r : flown.steps) sum += r.decision_ms.value_or(0);
      timing["decision_ms"] = sim::roundForFile(sum, 1e-3);
    } else {
      timing["decision_ms"] = nullptr;
    }
    Json entry;
    entry["index"] = index;
    entry["episode"] = line;
    entry["timing"] = timing;
    std::string text = entry.dump() + "\n";
    // Read back from the object the journal holds, as a resumed run reads it.
    if (root)
      keep(index, text, detail::resultFrom(journalFile, std::move(line), std::move(timing)));
    return text;
  };
  auto run = [&](int worker, long long index) -> std::string {
    std::string text;
    if (distributed) {
      text = fly(worker, index);  // clusterEpisodes names the rank and the episode
    } else {
      try {
        text = fly(worker, index);
      } catch (const Error& e) {
        throw Error(plan.nameOf(index) + ": " + e.what());
      }
    }
    if (root && !text.empty() && config.after_journaled) config.after_journaled(index);
    return text;
  };

  // 3. The pending episodes in rounds. One process: a single round (nobody to wait for), rank
  // 0 journaling each episode as it finishes. Distributed: rounds of about kRoundSeconds across
  // the ranks; rank 0 journals its own episodes as they finish and the others' once the round
  // has gathered them, so that a killed job loses at most a round of the other ranks' work.
  ParallelOptions po;
  po.threads = threads;
  if (root && progress) po.progress = [&](long long, long long) { report(); };
  WorkerPool pool(threads,
                  [&](int worker) { environments[static_cast<std::size_t>(worker)].clear(); });
  const long long minRound = static_cast<long long>(ranks) * threads * kMinRoundPerWorker;
  const long long maxRound = static_cast<long long>(ranks) * threads * kMaxRoundPerWorker;
  long long roundSize = distributed ? minRound : static_cast<long long>(pending.size());
  for (std::size_t at = 0; at < pending.size();) {
    const std::size_t n =
        std::min<std::size_t>(static_cast<std::size_t>(roundSize), pending.size() - at);
    const std::vector<long long> jobs(pending.begin() + static_cast<std::ptrdiff_t>(at),
                                      pending.begin() + static_cast<std::ptrdiff_t>(at + n));
    at += n;
    const bool lastRound = at >= pending.size();
    const std::vector<int> owners = ownersOf(jobs, config.dumps, ranks);
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<std::string> texts = cluster::clusterEpisodes(
        jobs, po, run, [&](long long index) { return plan.nameOf(index); },
        [&](std::size_t k) { return owners[k]; }, &pool);
    if (!distributed) continue;
    if (root) {
      try {
        for (std::size_t k = 0; k < jobs.size(); ++k) {
          if (owners[k] == 0 || texts[k].empty()) continue;
          const long long index = jobs[k];
          const Json entry = json::parse(texts[k], journalFile);
          keep(index, texts[k],
               detail::resultFrom(journalFile, entry.at("episode"), entry.at("timing")));
          if (config.after_journaled) config.after_journaled(index);
        }
      } catch (...) {
        error = std::current_exception();
      }
      if (!lastRound) report();  // the last one is reported once, below
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double rate = double(n) / std::max(seconds, 1e-3);
      roundSize = std::clamp<long long>(std::llround(rate * kRoundSeconds), minRound, maxRound);
    }
    cluster::agree(error);
    roundSize = std::stoll(cluster::broadcast(std::to_string(roundSize)));
  }
  pool.finish();
  report();

  // 4. Rank 0 writes the folder by index (the same bytes whatever the ranks, threads, order or
  // runs), agreed so that every rank ends with its verdict.
  EvalReport out;
  if (root) {
    try {
      std::vector<const Result*> mine;
      for (long long i : plan.indices) mine.push_back(&*results[static_cast<std::size_t>(i)]);
      const fs::path outFolder = detail::absoluteFolder(config.out);
      if (config.shard) {
        out =
            detail::writeShard(folder->staging(), outFolder, plan.provenance, *config.shard, mine);
      } else {
        out = detail::writeEvaluation(folder->staging(), outFolder, plan.provenance, mine);
      }
      folder->commit();
      cleanup.done = true;
      journal->remove();
      const std::string earlier =
          resumed ? " (" + std::to_string(resumed) + " from an earlier run)" : "";
      if (config.shard) {
        out.summary = "shard " + cluster::shardText(*config.shard) + ": " + std::to_string(total) +
                      " of " + std::to_string(count) + " episodes" + earlier +
                      (total > 0 ? ", " + detail::figures(out) : "") + "; results in " +
                      config.out + " (fsdvln eval merge puts the shards together)";
      } else {
        out.summary = std::to_string(count) + " episodes" + earlier + ", " + detail::figures(out) +
                      "; results in " + config.out;
      }
    } catch (...) {
      error = std::current_exception();
    }
  }
  cluster::agree(error);
  out.episodes = total;
  out.resumed = resumed;
  out.summary = cluster::broadcast(out.summary);
  return out;
}

}  // namespace fsd::agent::eval
