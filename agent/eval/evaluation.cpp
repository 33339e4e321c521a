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

// What one finished episode leaves: its episodes.jsonl object and its timing.jsonl object, as
// the journal stores them, and what the summary counts, read back from the first so that a
// resumed run and an uninterrupted one aggregate the same (rounded) numbers.
struct Result {
  Json line;
  Json timing;
  sim::EpisodeMetrics metrics;
  sim::EndReason reason = sim::EndReason::None;
};

Result resultFrom(const std::string& source, Json line, Json timing) {
  Result r;
  json::ObjectReader reader(source, line, "/episode");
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

fs::path absoluteFolder(const std::string& path) {
  fs::path p = fs::absolute(path).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}

// A path as a file in `folder` names it (DESIGN.md: paths inside a file are relative to it).
std::string relativeTo(const fs::path& folder, const std::string& path) {
  const fs::path rel = fs::absolute(path).lexically_normal().lexically_relative(folder);
  return rel.empty() ? fs::absolute(path).lexically_normal().string() : rel.generic_string();
}

std::string errnoText() {
  return std::strerror(errno);
}

// The journal of finished episodes: a header line naming the arguments (so that a run with other
// ones is refused instead of mixing results), then one line per episode, appended with one
// write(2) each as episodes finish, so that a killed run loses at most the line being written.
// Locked while a run holds it, so that two runs never append to one journal.
class Journal {
 public:
  Journal(std::string path, const std::string& out, const Json& header, bool force, long long count)
      : path_(std::move(path)) {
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
      const Json& episode = r.require("episode", "an object");
      const Json& timing = r.require("timing", "an object");
      if (!timing.is_object()) r.failAt("timing", "an object");
      finished_.emplace(index, resultFrom(source, episode, timing));
    }
    if (complete < text.size() && ::ftruncate(fd_, static_cast<off_t>(complete)) != 0) {
      throw Error(path_ + ": cannot write: " + errnoText());
    }
  }

  static Json parseLine(const std::string& content, const std::string& label, int line) {
    try {
      return json::parse(content, label);
    } catch (const Error& err) {
      // parse() counts lines within the one line it saw; name the file's line instead.
      std::string msg = err.what();
      const std::string prefix = label + ":1:";
      if (msg.rfind(prefix, 0) == 0) {
        msg = label + ":" + std::to_string(line) + ":" + msg.substr(prefix.size());
      }
      throw Error(msg + " (use --force to start over)");
    }
  }

  std::string path_;
  int fd_ = -1;
  std::map<long long, Result> finished_;
  bool appended_ = false;
};

std::string percent(double rate) {
  return fixed(100 * rate) + " %";
}
std::string optionalFixed(const std::optional<double>& v, int decimals) {
  return v ? fixed(*v, decimals) : std::string("n/a");
}

// The words end reasons are counted under, in the summary's order.
const char* reasonKey(sim::EndReason r) {
  return r == sim::EndReason::None ? "policy_silent" : sim::toString(r);
}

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

EvalReport evaluate(const EvalConfig& config,
                    const std::function<void(const EvalProgress&)>& progress) {
  if (config.threads < 1) {
    throw Error("threads: expected at least 1, got " + std::to_string(config.threads));
  }
  if (config.dumps < 0) {
    throw Error("dumps: expected 0 or more episodes, got " + std::to_string(config.dumps));
  }
  if (config.limit && *config.limit < 1) {
    throw Error("limit: expected at least 1 episode, got " + std::to_string(*config.limit));
  }
  const std::vector<sim::Episode> episodes = sim::loadEpisodes(config.data);
  if (episodes.empty()) throw Error(config.data + ": expected at least one episode, got none");
  const long long count =
      std::min<long long>(config.limit.value_or(static_cast<long long>(episodes.size())),
                          static_cast<long long>(episodes.size()));

  // The policy's inputs, checked once here so that a bad one fails before anything is written:
  // the model (loaded once, shared by every episode's policy) and the data set's vocabulary.
  PolicyOptions base;
  base.model_path = config.model;
  base.sample_steps = config.sample_steps;
  preparePolicy(config.policy, base);
  const std::string vocab = (fs::path(config.data).parent_path() / "vocab.json").string();
  if (fs::exists(vocab)) base.dataset_vocab_path = vocab;
  const bool oracle = config.policy == "oracle";
  // The oracle is the one policy handed the reference (its job is to replay it).
  auto optionsFor = [&](long long index) {
    PolicyOptions o = base;
    o.seed = mixSeed(config.seed, static_cast<std::uint64_t>(index));
    const sim::Episode& e = episodes[static_cast<std::size_t>(index)];
    if (oracle) {
      o.reference_actions = e.reference_actions;
      o.episode_id = e.episode_id;
    }
    return o;
  };
  makePolicy(config.policy, optionsFor(0));
  // fsd flies through the dual-system runtime (lockstep unless told otherwise).
  // blind is fsd with every frame blanked, through the same runtime.
  const bool blind = config.policy == "blind";
  const bool dual = config.policy == "fsd" || blind;
  DualSystemConfig dualConfig = config.dual.value_or(DualSystemConfig{});
  if (!dual && config.dual && config.dual->mode != DualMode::Lockstep)
    throw Error("mode: " + std::string(toString(config.dual->mode)) +
                " is the dual-system runtime's, for policy fsd; policy '" + config.policy +
                "' flies synchronously");
  dualConfig.sample_steps = config.sample_steps;
  dualConfig.blank_frames = config.blank_frames || blind;
  checkDualSystemConfig(dualConfig);

  // Every world once, read here so that a missing one fails before any work; each worker
  // copies the ones it meets into environments of its own.
  std::map<std::string, worlds::World> worldFiles;
  for (long long i = 0; i < count; ++i) {
    const std::string& path = episodes[static_cast<std::size_t>(i)].world_path;
    if (!worldFiles.count(path)) worldFiles.emplace(path, worlds::loadWorld(path));
  }

  const fs::path outFolder = absoluteFolder(config.out);
  const std::string dataHash = sha256File(config.data);
  const std::string modelHash = config.model.empty() ? "" : sha256File(config.model);
  Json header;
  header["schema"] = kJournalSchema;
  header["data"] = fs::absolute(config.data).lexically_normal().string();
  header["data_sha256"] = dataHash;
  header["policy"] = config.policy;
  header["model"] = config.model.empty()
                        ? Json(nullptr)
                        : Json(fs::absolute(config.model).lexically_normal().string());
  header["model_sha256"] = config.model.empty() ? Json(nullptr) : Json(modelHash);
  header["episodes"] = count;
  header["seed"] = config.seed;
  header["blank_frames"] = config.blank_frames;
  header["sample_steps"] = config.sample_steps;
  header["convention"] = sim::toString(config.convention);
  const auto modeJson = [&] {
    Json m = Json::object();
    m["name"] = toString(dualConfig.mode);
    if (dualConfig.mode != DualMode::Lockstep) m["fresh"] = dualConfig.fresh;
    if (dualConfig.mode == DualMode::Virtual) {
      m["slow_ms"] = dualConfig.slow_ms;
      m["fast_pass_ms"] = dualConfig.fast_pass_ms;
    }
    if (dualConfig.mode == DualMode::Async) m["time_scale"] = dualConfig.time_scale;
    return m;
  };
  // Only the dual-system runtime's runs have a mode (the files of other policies keep their
  // bytes).
  if (dual) header["mode"] = modeJson();

  StagingFolder folder(config.out, evaluationKind(), config.force);
  Journal journal(journalPath(config.out), config.out, header, config.force, count);
  // A run that fails before it finished any episode leaves no journal behind.
  struct Cleanup {
    Journal& journal;
    bool done = false;
    ~Cleanup() {
      if (!done && !journal.appended()) journal.remove();
    }
  } cleanup{journal};

  std::vector<std::optional<Result>> results(static_cast<std::size_t>(count));
  long long successes = 0;
  for (auto& [index, result] : journal.finished()) {
    successes += result.metrics.success;
    results[static_cast<std::size_t>(index)] = std::move(result);
  }
  std::vector<long long> pending;
  long long redumps = 0;  // journaled episodes flown again for their dumps only
  std::vector<char> journaled(static_cast<std::size_t>(count), 0);
  for (long long i = 0; i < count; ++i) journaled[std::size_t(i)] = results[std::size_t(i)] ? 1 : 0;
  for (long long i = 0; i < count; ++i) {
    if (!journaled[std::size_t(i)]) {
      pending.push_back(i);
    } else if (i < config.dumps) {
      pending.push_back(i);
      ++redumps;
    }
  }
  const long long resumed = count - static_cast<long long>(pending.size()) + redumps;
  const fs::path dumpsDir = fs::path(folder.staging()) / "dumps";
  if (config.dumps > 0) fs::create_directories(dumpsDir);

  std::mutex mutex;  // the journal and the results
  std::atomic<long long> doneNow{0}, successCount{successes};
  auto report = [&] {
    if (!progress) return;
    EvalProgress p;
    p.total = count;
    p.resumed = resumed;
    p.done = resumed + doneNow;
    p.successes = successCount;
    progress(p);
  };

  // Per worker: one environment per world, made, used and destroyed on the worker's thread (a
  // GL context is current only on the thread that made it).
  const int threads =
      static_cast<int>(std::max<long long>(1, std::min<long long>(config.threads, pending.size())));
  std::vector<std::map<std::string, std::unique_ptr<Environment>>> environments(
      static_cast<std::size_t>(threads));
  ParallelOptions po;
  po.threads = threads;
  po.progress = [&](long long, long long) { report(); };
  po.worker_done = [&](int worker) { environments[static_cast<std::size_t>(worker)].clear(); };
  parallelEpisodes(static_cast<long long>(pending.size()), po, [&](int worker, long long job) {
    const long long index = pending[static_cast<std::size_t>(job)];
    const sim::Episode& episode = episodes[static_cast<std::size_t>(index)];
    auto& mine = environments[static_cast<std::size_t>(worker)];
    std::unique_ptr<Environment>& env = mine[episode.world_path];
    if (!env) {
      env = std::make_unique<Environment>(worldFiles.at(episode.world_path), config.environment);
    }
    const sim::ResolvedEpisode run = sim::resolveEpisode(episode, {});
    std::unique_ptr<Policy> policy;
    std::optional<RunRecorder> recorder;
    if (index < config.dumps) {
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
      flown = runDualSystem(*env, base.model, run, dc, needs, onStep);
    } else {
      policy = makePolicy(config.policy, optionsFor(index));
      if (config.blank_frames) {
        policy = std::make_unique<BlankFramesPolicy>(std::move(policy), config.environment.camera);
      }
      flown = runEpisode(*env, *policy, run, needs, onStep);
    }
    if (recorder) recorder->finish(flown, run, env->world());
    // Journaled by an earlier run: only its dump was missing.
    if (journaled[static_cast<std::size_t>(index)]) return;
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
      double total = 0;
      for (const StepTiming& t : flown.timing) {
        if (t.fast_ms) {
          fastPer.push_back(sim::roundForFile(*t.fast_ms, 1e-3));
          slowPer.push_back(sim::roundForFile(t.slow_ms.value_or(0), 1e-3));
        }
      }
      for (double ms : measuredDecisionMs(flown, dualConfig.mode)) {
        per.push_back(sim::roundForFile(ms, 1e-3));
        total += ms;
      }
      timing["decision_ms"] = sim::roundForFile(total, 1e-3);
      timing["decision_ms_per_action"] = per;
      // Per decision (a chunk's first action): the fast system's K passes, and the slow
      // system's encode of the newest frame before it.
      timing["fast_ms_per_decision"] = fastPer;
      timing["slow_ms_per_decision"] = slowPer;
    } else if (policy->timesDecisions()) {
      double total = 0;
      for (const sim::StepRecord& r : flown.steps) total += r.decision_ms.value_or(0);
      timing["decision_ms"] = sim::roundForFile(total, 1e-3);
    } else {
      timing["decision_ms"] = nullptr;
    }
    Json entry;
    entry["index"] = index;
    entry["episode"] = line;
    entry["timing"] = timing;
    const std::string text = entry.dump() + "\n";
    // Read back from the object the journal holds, as a resumed run reads it.
    Result result = resultFrom(journalPath(config.out), std::move(line), std::move(timing));
    {
      std::lock_guard<std::mutex> lock(mutex);
      journal.append(text);
      successCount += result.metrics.success;
      results[static_cast<std::size_t>(index)] = std::move(result);
      ++doneNow;
    }
    if (config.after_journaled) config.after_journaled(index);
  });
  report();

  // Everything by index: the same bytes whatever the threads, the order they finished in, or
  // how many runs it took.
  std::string episodesText, timingText;
  std::vector<sim::EpisodeMetrics> all;
  std::map<std::string, long long> reasons;
  for (sim::EndReason r :
       {sim::EndReason::Stop, sim::EndReason::Collision, sim::EndReason::StepLimit,
        sim::EndReason::OutOfBounds, sim::EndReason::None}) {
    reasons[reasonKey(r)] = 0;
  }
  long long wins = 0;
  for (const std::optional<Result>& r : results) {
    episodesText += r->line.dump() + "\n";
    timingText += r->timing.dump() + "\n";
    all.push_back(r->metrics);
    ++reasons[reasonKey(r->reason)];
    wins += r->metrics.success;
  }
  EvalReport out;
  out.episodes = count;
  out.resumed = resumed;
  out.aggregate = sim::aggregate(all);
  out.aggregate.convention = config.convention;
  out.success_interval = wilsonInterval(wins, count);

  Json summary;
  summary["schema"] = kSummarySchema;
  summary["policy"] = config.policy;
  Json model = nullptr;
  if (!config.model.empty()) {
    model = Json::object();
    model["file"] = relativeTo(outFolder, config.model);
    model["sha256"] = modelHash;
  }
  summary["model"] = model;
  Json data;
  data["file"] = relativeTo(outFolder, config.data);
  data["sha256"] = dataHash;
  data["episodes_in_file"] = episodes.size();
  summary["data"] = data;
  summary["episodes"] = count;
  summary["seed"] = config.seed;
  summary["blank_frames"] = config.blank_frames;
  summary["sample_steps"] = config.sample_steps;
  summary["convention"] = sim::toString(config.convention);
  if (dual) summary["mode"] = modeJson();
  if (config.dumps > 0) summary["dumps"] = std::min(config.dumps, count);
  summary["metrics"] = sim::aggregateToJson(out.aggregate);
  Json ci;
  ci["method"] = "wilson";
  ci["level"] = 0.95;
  ci["successes"] = wins;
  ci["low"] = sim::roundForFile(out.success_interval.low);
  ci["high"] = sim::roundForFile(out.success_interval.high);
  summary["success_rate_ci95"] = ci;
  Json ends = Json::object();
  for (sim::EndReason r :
       {sim::EndReason::Stop, sim::EndReason::Collision, sim::EndReason::StepLimit,
        sim::EndReason::OutOfBounds, sim::EndReason::None}) {
    ends[reasonKey(r)] = reasons[reasonKey(r)];
  }
  summary["end_reasons"] = ends;

  const sim::AggregateMetrics& a = out.aggregate;
  Table table({{"field", Table::Align::Left}, {"value", Table::Align::Left}});
  table.addRow({"policy", config.policy + (config.blank_frames ? " (blank frames)" : "")});
  table.addRow({"model", config.model.empty()
                             ? std::string("none")
                             : model["file"].get<std::string>() + " (sha256 " + modelHash + ")"});
  table.addRow({"data", data["file"].get<std::string>() + " (sha256 " + dataHash + ")"});
  table.addRow({"episodes", std::to_string(count) + " of " + std::to_string(episodes.size())});
  table.addRow({"seed", std::to_string(config.seed)});
  if (config.sample_steps > 0)
    table.addRow({"sample steps (K)", std::to_string(config.sample_steps)});
  table.addRow({"convention", sim::toString(config.convention)});
  if (dual) table.addRow({"mode", modeJson().dump()});
  table.addRow({"SR", percent(a.success_rate) + " (95 % Wilson interval " +
                          percent(out.success_interval.low) + " to " +
                          percent(out.success_interval.high) + ")"});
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
  const std::string markdown =
      "# Evaluation: " + config.policy + " on " + data["file"].get<std::string>() + " (" +
      sim::toString(config.convention) + " metrics)\n\n" + table.markdown();

  const fs::path staging(folder.staging());
  writeFileAtomic((staging / "episodes.jsonl").string(), episodesText);
  writeFileAtomic((staging / "timing.jsonl").string(), timingText);
  writeFileAtomic((staging / "summary.md").string(), markdown);
  writeFileAtomic((staging / "summary.json").string(), json::dumpReadable(summary));
  folder.commit();
  cleanup.done = true;
  journal.remove();

  out.summary = std::to_string(count) + " episodes" +
                (resumed ? " (" + std::to_string(resumed) + " from an earlier run)" : "") +
                ", SR " + percent(a.success_rate) + " [" + percent(out.success_interval.low) +
                ", " + percent(out.success_interval.high) + "], OSR " +
                percent(a.oracle_success_rate) + ", SPL " + optionalFixed(a.spl, 3) + ", NE " +
                fixed(a.ne_m, 1) + " m, collisions " + percent(a.collision_rate) + "; results in " +
                config.out;
  return out;
}

}  // namespace fsd::agent::eval
