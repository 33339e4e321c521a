#include "agent/eval/latency.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "agent/eval/evaluation.h"
#include "agent/model/fsd_model.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "core/sha256.h"
#include "core/staging.h"
#include "core/stats.h"
#include "core/table.h"
#include "core/text.h"

namespace fsd::agent::eval {

namespace fs = std::filesystem;
using json::Json;

namespace {

struct Mode {
  std::string key, label;
  DualSystemConfig config;
  int threads = 1;
};

struct Stats {
  std::size_t n = 0;
  double mean = 0, median = 0, p95 = 0;
};

Stats stats(const std::vector<double>& v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / double(v.size());
  s.median = nearestRankQuantile(v, 0.5);
  s.p95 = nearestRankQuantile(v, 0.95);
  return s;
}

struct ModeResult {
  std::vector<double> decision_ms;  // per action: what the UAV waited
  std::vector<double> fast_ms;      // per decision: the K passes
  std::vector<double> pipeline_ms;  // per decision: slow encode + fast passes
  std::vector<long long> steps;     // per episode
  std::vector<double> episode_decision_ms;
  std::vector<bool> success;
  double sr = 0;
};

std::vector<Json> readLines(const std::string& path) {
  std::vector<Json> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(json::parse(line, path));
  return out;
}

std::vector<double> numbers(const Json& list) {
  std::vector<double> v;
  if (list.is_array())
    for (const Json& x : list) v.push_back(x.get<double>());
  return v;
}

ModeResult readMode(const std::string& dir, bool declared) {
  ModeResult r;
  const std::vector<Json> episodes = readLines(dir + "/episodes.jsonl");
  const std::vector<Json> timing = readLines(dir + "/timing.jsonl");
  long long wins = 0;
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    const Json& e = episodes[i];
    const Json& t = timing.at(i);
    r.steps.push_back(e["steps"].get<long long>());
    const bool ok = e["metrics"]["success"].get<bool>();
    r.success.push_back(ok);
    wins += ok;
    // virtual: the declared schedule's latencies (the episode's); the others: measured.
    const std::vector<double> per =
        numbers(declared ? e["decision_ms_per_action"] : t["decision_ms_per_action"]);
    double total = 0;
    for (double x : per) total += x;
    r.decision_ms.insert(r.decision_ms.end(), per.begin(), per.end());
    r.episode_decision_ms.push_back(total);
    const std::vector<double> f = numbers(t["fast_ms_per_decision"]),
                              s = numbers(t["slow_ms_per_decision"]);
    for (std::size_t k = 0; k < f.size(); ++k) {
      r.fast_ms.push_back(f[k]);
      r.pipeline_ms.push_back(f[k] + (k < s.size() ? s[k] : 0));
    }
  }
  r.sr = episodes.empty() ? 0 : double(wins) / double(episodes.size());
  return r;
}

std::string machine() {
  std::ifstream in("/proc/cpuinfo");
  std::string line, name = "unknown CPU";
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      name = line.substr(line.find(':') + 2);
      break;
    }
  }
  return name + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores";
}

const FolderKind& latencyKind() {
  static const FolderKind kind = [] {
    FolderKind k{"a latency table folder", "latency.json", "fsdvln.latency/1", {}};
    k.contents = {"latency.md", "table2.csv", "table3.csv"};
    for (const char* m : {"lockstep", "async", "async_fresh", "virtual"})
      for (const char* f : {"summary.json", "summary.md", "episodes.jsonl", "timing.jsonl"})
        k.contents.push_back(std::string("runs/") + m + "/" + f);
    return k;
  }();
  return kind;
}

std::string ms3(const Stats& s) {
  return fixed(s.mean, 3) + " / " + fixed(s.median, 3) + " / " + fixed(s.p95, 3);
}

}  // namespace

LatencyReport latencyTables(const LatencyConfig& config,
                            const std::function<void(const std::string&)>& progress) {
  if (config.limit < 1)
    throw Error("limit: expected at least 1 episode, got " + std::to_string(config.limit));
  if (!(config.time_scale > 0 && config.time_scale <= 100))
    throw Error("time_scale: expected a number above 0 to 100, got " + fixed(config.time_scale, 6));
  if (config.model.empty()) throw Error("model: the fsd model file is required");
  // The model and the data are checked by the first evaluation before it writes anything.
  StagingFolder folder(config.out, latencyKind(), config.force);
  const fs::path staging(folder.staging());
  fs::create_directories(staging / "runs");

  std::vector<Mode> modes;
  DualSystemConfig base;
  base.time_scale = config.time_scale;
  modes.push_back({"lockstep", "lockstep", base, config.threads});
  base.mode = DualMode::Async;
  modes.push_back({"async", "async", base, 1});
  base.fresh = true;
  modes.push_back({"async_fresh", "async, fresh", base, 1});
  base.fresh = false;
  base.mode = DualMode::Virtual;
  modes.push_back({"virtual", "virtual (async's latencies)", base, config.threads});

  std::map<std::string, ModeResult> results;
  double declaredSlow = 0, declaredPass = 0;
  for (Mode& m : modes) {
    if (m.key == "virtual") {
      // The async run's medians, declared.
      const ModeResult& a = results.at("async");
      std::vector<double> slow;
      for (std::size_t i = 0; i < a.pipeline_ms.size(); ++i)
        slow.push_back(a.pipeline_ms[i] - a.fast_ms[i]);
      const int K = model::FsdModel::load(config.model).config().fast.diffusion.sample_steps;
      declaredSlow = nearestRankQuantile(slow, 0.5);
      declaredPass = nearestRankQuantile(a.fast_ms, 0.5) / double(K);
      m.config.slow_ms = declaredSlow;
      m.config.fast_pass_ms = declaredPass;
    }
    EvalConfig ec;
    ec.data = config.data;
    ec.policy = "fsd";
    ec.model = config.model;
    ec.threads = m.threads;
    ec.limit = config.limit;
    ec.seed = config.seed;
    ec.dual = m.config;
    ec.out = (staging / "runs" / m.key).string();
    ec.force = true;
    if (progress) progress(m.label + ": " + std::to_string(config.limit) + " episodes");
    evaluate(ec, [&](const EvalProgress& p) {
      if (progress && p.done == p.total)
        progress(m.label + ": " + std::to_string(p.done) + " episodes, SR " +
                 fixed(100.0 * double(p.successes) / double(std::max(1LL, p.done)), 1) + " %");
    });
    results[m.key] = readMode(ec.out, m.key == "virtual");
  }

  const std::size_t n = results.at("lockstep").steps.size();
  std::vector<bool> allSolve(n, true);
  for (const auto& [key, r] : results)
    for (std::size_t i = 0; i < n; ++i) allSolve[i] = allSolve[i] && r.success[i];
  long long solvedByAll = 0;
  for (bool b : allSolve) solvedByAll += b;

  Table t2({{"mode", Table::Align::Left},
            {"decisions", Table::Align::Right},
            {"single action generation, ms (mean / median / p95)", Table::Align::Right},
            {"data preparation + action generation, ms", Table::Align::Right},
            {"decision latency per action, ms", Table::Align::Right}});
  Table t3({{"mode", Table::Align::Left},
            {"SR", Table::Align::Right},
            {"total steps", Table::Align::Right},
            {"total decision time, s", Table::Align::Right},
            {"steps, episodes all solve", Table::Align::Right},
            {"decision time, s, episodes all solve", Table::Align::Right}});
  Json doc;
  doc["schema"] = "fsdvln.latency/1";
  Json rows = Json::array();
  for (const Mode& m : modes) {
    const ModeResult& r = results.at(m.key);
    const Stats f = stats(r.fast_ms), p = stats(r.pipeline_ms), d = stats(r.decision_ms);
    t2.addRow({m.label, std::to_string(f.n), ms3(f), ms3(p), ms3(d)});
    long long steps = 0, stepsAll = 0;
    double total = 0, totalAll = 0;
    for (std::size_t i = 0; i < n; ++i) {
      steps += r.steps[i];
      total += r.episode_decision_ms[i];
      if (allSolve[i]) {
        stepsAll += r.steps[i];
        totalAll += r.episode_decision_ms[i];
      }
    }
    t3.addRow({m.label, fixed(100 * r.sr, 1) + " %", std::to_string(steps), fixed(total / 1000, 3),
               std::to_string(stepsAll), fixed(totalAll / 1000, 3)});
    Json row;
    row["mode"] = m.key;
    row["episodes"] = n;
    row["success_rate"] = r.sr;
    row["decisions"] = f.n;
    row["fast_ms"] = {{"mean", f.mean}, {"median", f.median}, {"p95", f.p95}};
    row["pipeline_ms"] = {{"mean", p.mean}, {"median", p.median}, {"p95", p.p95}};
    row["decision_ms"] = {{"mean", d.mean}, {"median", d.median}, {"p95", d.p95}};
    row["total_steps"] = steps;
    row["total_decision_s"] = total / 1000;
    row["solved_by_all"] = {
        {"episodes", solvedByAll}, {"steps", stepsAll}, {"decision_s", totalAll / 1000}};
    rows.push_back(row);
  }
  const double lockMean = stats(results.at("lockstep").decision_ms).mean;
  const double asyncMean = stats(results.at("async").decision_ms).mean;
  double lockTotal = 0, asyncTotal = 0;
  for (double x : results.at("lockstep").episode_decision_ms) lockTotal += x;
  for (double x : results.at("async").episode_decision_ms) asyncTotal += x;

  const std::string header =
      "- model: " + config.model + " (sha256 " + sha256File(config.model) + ")\n" +
      "- episodes: the first " + std::to_string(n) + " of " + config.data + " (sha256 " +
      sha256File(config.data) + "), seed " + std::to_string(config.seed) + "\n" +
      "- async time scale: " + fixed(config.time_scale, 4) +
      " (wall seconds per simulated second of flight); async flies one episode at a time\n" +
      "- virtual: the async run's medians declared, slow " + fixed(declaredSlow, 3) +
      " ms per frame, fast " + fixed(declaredPass, 4) + " ms per pass, at a real UAV's pace\n" +
      "- machine: " + machine() + "\n" +
      "- episodes every mode solves: " + std::to_string(solvedByAll) + "\n";
  std::string md = "# Latency: Tables 2 and 3\n\n" + header +
                   "\n## Table 2: per-action latency (ms)\n\n" + t2.markdown() +
                   "\nsingle action generation: the fast system's K passes of one decision; data "
                   "preparation + action generation: that and the slow system's encode of the "
                   "newest frame; decision latency: from \"at the waypoint, its frame exists\" "
                   "to \"action committed\" (0 when committed before arrival).\n" +
                   "\n## Table 3: total steps and decision time\n\n" + t3.markdown();
  const std::string summary =
      "async decision latency " + fixed(asyncMean, 3) + " ms per action vs lockstep " +
      fixed(lockMean, 3) + " ms (" +
      (asyncMean > 0 ? fixed(lockMean / asyncMean, 1) + "x" : std::string("async 0")) +
      " lower); total decision time " + fixed(asyncTotal / 1000, 2) + " s vs " +
      fixed(lockTotal / 1000, 2) + " s (" +
      fixed(lockTotal > 0 ? 100 * (1 - asyncTotal / lockTotal) : 0, 1) + " % below)";
  md += "\n" + summary + "\n";
  doc["model"] = config.model;
  doc["data"] = config.data;
  doc["episodes"] = n;
  doc["seed"] = config.seed;
  doc["time_scale"] = config.time_scale;
  doc["declared"] = {{"slow_ms", declaredSlow}, {"fast_pass_ms", declaredPass}};
  doc["machine"] = machine();
  doc["rows"] = rows;
  writeFileAtomic((staging / "latency.md").string(), md);
  writeFileAtomic((staging / "table2.csv").string(), t2.csv());
  writeFileAtomic((staging / "table3.csv").string(), t3.csv());
  writeFileAtomic((staging / "latency.json").string(), json::dumpReadable(doc));
  folder.commit();
  return {md, summary};
}

}  // namespace fsd::agent::eval
