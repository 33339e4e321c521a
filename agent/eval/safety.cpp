#include "agent/eval/safety.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>

#include "agent/eval/evaluation.h"
#include "agent/runtime/run_recorder.h"
#include "core/bytes.h"
#include "core/chart.h"
#include "core/cluster.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/sha256.h"
#include "core/stats.h"
#include "core/text.h"
#include "instructions/dataset.h"
#include "render/image_io.h"
#include "render/top_down_map.h"
#include "sim/episode_bytes.h"
#include "sim/metrics_json.h"
#include "sim/step_record_json.h"
#include "worlds/world_json.h"

namespace fsd::agent::eval {

namespace fs = std::filesystem;
using json::Json;

namespace {

// One family's episodes, generated or read.
struct FamilySet {
  std::string name;
  bool generated = false;
  std::string file;  // generated: relative to the output folder; data: as given
  std::vector<sim::Episode> episodes;
};

// One flight's measurements (an episodes.jsonl line).
struct Flight {
  bool collided = false, success = false;
  std::optional<sim::Contact> contact;
  std::string reason;
  long long steps = 0, near_miss_steps = 0, interventions = 0;
  std::map<std::string, long long> by_reason;
  double start_clearance_m = 0, min_clearance_m = 0;
  double spl = 0, ne_m = 0;
  double wall_ms = 0, shield_us = 0;  // measured: timing.jsonl only
  Json line;
};

constexpr double kClearanceCap = 100;  // beyond this a clearance is written as the cap

double capped(double c) {
  return std::isfinite(c) ? std::min(c, kClearanceCap) : kClearanceCap;
}

Json vec3(worlds::Vec3 v) {
  return Json::array({sim::roundForFile(v.x), sim::roundForFile(v.y), sim::roundForFile(v.z)});
}

// The one place a flight's shield setting has a name.
const char* shieldWord(bool on) {
  return on ? "on" : "off";
}

// Measures a flown episode: the least clearance along every move (exact, sim/clearance.h),
// near-miss steps, interventions, the metrics.
Flight measure(const RunResult& run, const sim::ResolvedEpisode& episode, const sim::Simulator& sim,
               const SafetyConfig& config) {
  Flight f;
  const std::vector<sim::StepRecord>& steps = run.steps;
  const sim::ClearanceIndex& index = sim.clearanceIndex();
  f.start_clearance_m = capped(index.clearance(steps.front().position));
  f.min_clearance_m = kClearanceCap;
  for (std::size_t i = 1; i < steps.size(); ++i) {
    const worlds::Vec3 a = steps[i - 1].position, b = steps[i].position;
    // The least clearance along a move is at most the clearance at its start: only what is
    // within that can be nearer (ClearanceIndex::segmentClearance's reach).
    const double reach = std::min(kClearanceCap, index.clearance(a)) + 1e-9;
    const double c = capped(index.segmentClearance(a, b, reach));
    f.min_clearance_m = std::min(f.min_clearance_m, c);
    if (c < config.near_miss_m) ++f.near_miss_steps;
    if (steps[i].intervention) {
      ++f.interventions;
      ++f.by_reason[steps[i].intervention->reason];
    }
  }
  if (steps.size() == 1) f.min_clearance_m = f.start_clearance_m;
  f.steps = static_cast<long long>(steps.size()) - 1;
  f.collided = run.reason == sim::EndReason::Collision;
  if (f.collided) f.contact = steps.back().contact;
  const char* reason = sim::toString(run.reason);
  f.reason = reason ? reason : (run.policy_silent ? "silent" : "");
  if (const auto input = sim::metricsInput(episode)) {
    const sim::EpisodeMetrics m = sim::computeMetrics(steps, *input, config.convention);
    f.success = m.success;
    f.spl = m.spl.value_or(0);
    f.ne_m = m.ne_m;
  }
  return f;
}

Json flightLine(const Flight& f, const FamilySet& family, long long index, bool shield) {
  const sim::Episode& e = family.episodes[static_cast<std::size_t>(index)];
  Json line;
  line["family"] = family.name;
  line["index"] = index;
  line["episode_id"] = e.episode_id;
  line["world"] = e.world;
  line["shield"] = shieldWord(shield);
  line["collided"] = f.collided;
  if (f.contact) {
    line["contact"] = {{"building", f.contact->building}, {"point", vec3(f.contact->point)}};
  } else {
    line["contact"] = nullptr;
  }
  line["reason"] = f.reason.empty() ? Json(nullptr) : Json(f.reason);
  line["steps"] = f.steps;
  line["success"] = f.success;
  line["spl"] = sim::roundForFile(f.spl);
  line["ne_m"] = sim::roundForFile(f.ne_m);
  line["start_clearance_m"] = sim::roundForFile(f.start_clearance_m);
  line["min_clearance_m"] = sim::roundForFile(f.min_clearance_m);
  line["near_miss_steps"] = f.near_miss_steps;
  line["interventions"] = f.interventions;
  Json reasons = Json::object();
  for (const auto& [word, n] : f.by_reason) reasons[word] = n;
  line["interventions_by_reason"] = reasons;
  return line;
}

// Indices 0..n-1: the jobs of a phase, for cluster::clusterEpisodes.
std::vector<long long> indexList(std::size_t n) {
  std::vector<long long> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<long long>(i);
  return v;
}

// The progress of a phase: under mpirun a rank sees its own share (`done` of `share`); rank 0's
// bar shows the job's estimate from it (the shares are equal to one job).
long long jobShare(long long done, long long share, std::size_t total) {
  if (!cluster::distributed() || share <= 0) return done;
  return done * static_cast<long long>(total) / share;
}

// A flight as exact bytes (core/bytes.h), for the ranks of one job.
void putFlight(ByteWriter& out, const Flight& f) {
  out.put(f.collided).put(f.success).put(f.contact.has_value());
  if (f.contact) {
    const sim::Contact& c = *f.contact;
    out.put(c.point.x).put(c.point.y).put(c.point.z);
    out.put(c.normal.x).put(c.normal.y).put(c.normal.z).put(c.building);
  }
  out.put(f.reason).put(f.steps).put(f.near_miss_steps).put(f.interventions);
  out.put<std::uint64_t>(f.by_reason.size());
  for (const auto& [word, n] : f.by_reason) out.put(word).put(n);
  out.put(f.start_clearance_m).put(f.min_clearance_m).put(f.spl).put(f.ne_m);
  out.put(f.wall_ms).put(f.shield_us);
}

Flight getFlight(ByteReader& in) {
  Flight f;
  f.collided = in.get<bool>();
  f.success = in.get<bool>();
  if (in.get<bool>()) {
    sim::Contact c;
    c.point.x = in.get<double>();
    c.point.y = in.get<double>();
    c.point.z = in.get<double>();
    c.normal.x = in.get<double>();
    c.normal.y = in.get<double>();
    c.normal.z = in.get<double>();
    c.building = in.getString();
    f.contact = c;
  }
  f.reason = in.getString();
  f.steps = in.get<long long>();
  f.near_miss_steps = in.get<long long>();
  f.interventions = in.get<long long>();
  const auto reasons = in.get<std::uint64_t>();
  for (std::uint64_t k = 0; k < reasons; ++k) {
    std::string word = in.getString();
    f.by_reason[word] = in.get<long long>();
  }
  f.start_clearance_m = in.get<double>();
  f.min_clearance_m = in.get<double>();
  f.spl = in.get<double>();
  f.ne_m = in.get<double>();
  f.wall_ms = in.get<double>();
  f.shield_us = in.get<double>();
  return f;
}

// The report rank 0 made, for every rank to return.
void putReport(ByteWriter& out, const SafetyReport& r) {
  out.put<std::uint64_t>(r.results.size());
  for (const FamilyResult& f : r.results) {
    out.put(f.family).put(f.shield).put(f.episodes).put(f.collisions).put(f.successes);
    out.put(f.near_miss_episodes).put(f.steps).put(f.interventions);
    out.put(f.episodes_with_intervention).put(f.spl);
    out.put<std::uint64_t>(f.min_clearance_m.size());
    for (double c : f.min_clearance_m) out.put(c);
  }
  out.put<std::uint64_t>(r.budget_failures.size());
  for (const std::string& b : r.budget_failures) out.put(b);
  out.put(r.summary);
}

SafetyReport getReport(ByteReader& in) {
  SafetyReport r;
  r.results.resize(in.get<std::uint64_t>());
  for (FamilyResult& f : r.results) {
    f.family = in.getString();
    f.shield = in.getString();
    f.episodes = in.get<long long>();
    f.collisions = in.get<long long>();
    f.successes = in.get<long long>();
    f.near_miss_episodes = in.get<long long>();
    f.steps = in.get<long long>();
    f.interventions = in.get<long long>();
    f.episodes_with_intervention = in.get<long long>();
    f.spl = in.get<double>();
    f.min_clearance_m.resize(in.get<std::uint64_t>());
    for (double& c : f.min_clearance_m) c = in.get<double>();
  }
  r.budget_failures.resize(in.get<std::uint64_t>());
  for (std::string& b : r.budget_failures) b = in.getString();
  r.summary = in.getString();
  return r;
}

std::string rate(long long k, long long n) {
  return n > 0 ? fsd::format("%.2f", 100.0 * double(k) / double(n)) : "-";
}

std::string intervalText(long long k, long long n) {
  if (n <= 0) return "-";
  const Interval i = wilsonInterval(k, n);
  return fsd::format("[%.2f, %.2f]", 100 * i.low, 100 * i.high);
}

Json quantiles(const std::vector<double>& v) {
  if (v.empty()) return nullptr;
  return Json{{"min", sim::roundForFile(*std::min_element(v.begin(), v.end()))},
              {"p05", sim::roundForFile(nearestRankQuantile(v, 0.05))},
              {"p25", sim::roundForFile(nearestRankQuantile(v, 0.25))},
              {"p50", sim::roundForFile(nearestRankQuantile(v, 0.5))}};
}

// clearance.png: per shield setting, the histogram of per-episode least clearance.
void writeClearancePng(const std::vector<FamilyResult>& results, const SafetyConfig& config,
                       const std::string& path) {
  std::map<std::string, std::vector<double>> bySetting;
  for (const FamilyResult& r : results)
    for (double c : r.min_clearance_m) bySetting[r.shield].push_back(c);
  double hi = 10;
  for (const auto& [s, v] : bySetting)
    for (double c : v) hi = std::max(hi, std::min(std::ceil(c), 30.0));
  const double bin = 0.25;
  std::vector<chart::Panel> panels;
  for (const char* setting : {"off", "on"}) {
    auto it = bySetting.find(setting);
    if (it == bySetting.end()) continue;
    chart::Panel p;
    p.title = std::string("shield ") + setting + fsd::format(" (%zu episodes)", it->second.size());
    p.x = {0, hi, false, 0, "least clearance along the flight (m; dashed: UAV radius, margin)"};
    std::vector<long long> counts(static_cast<std::size_t>(std::ceil(hi / bin)), 0);
    for (double c : it->second) {
      const auto k = std::min(counts.size() - 1, static_cast<std::size_t>(std::max(0.0, c) / bin));
      ++counts[k];
    }
    long long top = 1;
    for (std::size_t k = 0; k < counts.size(); ++k) {
      top = std::max(top, counts[k]);
      if (counts[k] > 0)
        p.bars.push_back({double(k) * bin, double(k + 1) * bin, double(counts[k])});
    }
    p.y = {0, double(top) * 1.1, false, 0, "episodes"};
    p.bar_colour =
        std::string(setting) == "on" ? chart::Rgb{60, 120, 200} : chart::Rgb{200, 80, 60};
    // Dashed: the UAV's radius (a flight that reached it touched) and the shield's margin.
    p.marks.push_back({config.environment.sim.collision.uav_radius, ""});
    p.marks.push_back({config.margins.building_m, "margin"});
    panels.push_back(std::move(p));
  }
  if (panels.empty()) return;
  chart::writePanelsPng(panels, {}, path);
}

// collisions.png: one top-down map per world with every collision point, shield off as red
// crosses, shield on as blue rings.
void writeCollisionsPng(const std::map<std::string, worlds::World>& worldsByPath,
                        const std::map<std::string, std::vector<worlds::Vec2>>& off,
                        const std::map<std::string, std::vector<worlds::Vec2>>& on,
                        const std::string& path) {
  std::vector<cv::Mat> maps;
  for (const auto& [file, world] : worldsByPath) {
    render::MapConfig mc;
    mc.size_px = 640;
    mc.labels = false;
    render::TopDownMap map(world, mc);
    render::MapOverlay overlay;
    if (auto it = off.find(file); it != off.end()) overlay.collisions = it->second;
    cv::Mat image = map.draw(overlay);
    long long nOn = 0, nOff = overlay.collisions.size();
    if (auto it = on.find(file); it != on.end()) {
      for (const worlds::Vec2& p : it->second) {
        cv::circle(image, map.toPixel(p), 7, cv::Scalar(30, 90, 220), 2, cv::LINE_AA);
        ++nOn;
      }
    }
    const std::string title =
        fs::path(file).stem().string() +
        fsd::format(": %lld collisions shield off (x), %lld on (o)", nOff, nOn);
    cv::rectangle(image, {0, 0}, {image.cols, 30}, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::putText(image, title, {8, 21}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
    maps.push_back(image);
  }
  if (maps.empty()) return;
  // A grid of up to three maps per row, every cell the size of the largest map.
  int height = 0, width = 0;
  for (const cv::Mat& m : maps) height = std::max(height, m.rows), width = std::max(width, m.cols);
  const int cols = std::min<int>(3, static_cast<int>(maps.size()));
  const int rows = (static_cast<int>(maps.size()) + cols - 1) / cols;
  cv::Mat all(rows * height, cols * width, CV_8UC3, cv::Scalar::all(255));
  for (std::size_t i = 0; i < maps.size(); ++i) {
    const int r = static_cast<int>(i) / cols, c = static_cast<int>(i) % cols;
    maps[i].copyTo(all(cv::Rect(c * width, r * height, maps[i].cols, maps[i].rows)));
  }
  render::writePng(path, all);
}

}  // namespace

const FolderKind& safetyKind() {
  static const FolderKind kind = [] {
    FolderKind k{"a safety report",
                 "summary.json",
                 kSafetySchema,
                 {"episodes.jsonl", "report.md", "timing.jsonl", "clearance.png", "collisions.png",
                  "episodes/*.jsonl", "worlds/*"}};
    // The worst flights' run dumps, whatever a run dump holds.
    k.contents.push_back("dumps/*/trajectory.json");
    for (const std::string& c : runDumpKind().contents) k.contents.push_back("dumps/*/" + c);
    return k;
  }();
  return kind;
}

const char* toString(ShieldMode mode) {
  switch (mode) {
    case ShieldMode::Off: return "off";
    case ShieldMode::On: return "on";
    case ShieldMode::Both: return "both";
  }
  return "";
}

std::optional<ShieldMode> parseShieldMode(const std::string& word) {
  for (ShieldMode m : {ShieldMode::Off, ShieldMode::On, ShieldMode::Both})
    if (word == toString(m)) return m;
  return std::nullopt;
}

SafetyReport runSafety(const SafetyConfig& config,
                       const std::function<void(const SafetyProgress&)>& progress) {
  // ---- inputs, all checked before anything is written. Under mpirun every rank reads them
  // (the same on each) and rank 0 alone writes: a failure any rank meets is agreed
  // (core/cluster.h), so that every rank leaves with it, said once.
  PolicyOptions base;
  const bool oracle = config.policy == "oracle";
  bool takesFrames = false, takesDepth = false;
  std::map<std::string, worlds::World> worldFiles;  // by path as the episodes resolve it
  std::vector<FamilySet> families;
  struct WorldCopy {
    std::string source, file, bytes;
  };
  std::vector<WorldCopy> copies;
  std::optional<StagingFolder> folder;
  std::vector<std::vector<int>> usable;  // per generated family, the worlds with a place
  std::map<int, std::pair<std::unique_ptr<sim::Simulator>,
                          std::unique_ptr<instructions::ScenarioGenerator>>>
      checked;  // by world: what `usable` was found with
  std::exception_ptr early;
  try {
    if (config.threads < 1)
      throw Error("--threads: expected at least 1, got " + std::to_string(config.threads));
    if (config.families.empty() && config.data.empty())
      throw Error("--families: expected at least one family (" +
                  std::string(instructions::kFamilyNames) + ") or a --data file");
    if (!config.families.empty() && config.worlds.empty())
      throw Error("--worlds: expected at least one world file for the families");
    if (config.episodes < 1 || config.episodes > 1000000)
      throw Error("--episodes: expected 1 to 1000000 per family, got " +
                  std::to_string(config.episodes));
    if (config.max_collision_rate &&
        !(*config.max_collision_rate >= 0 && *config.max_collision_rate <= 1))
      throw Error("--max-collision-rate: expected 0 to 1, got " +
                  fsd::fixed(*config.max_collision_rate, 4));
    if (!(config.near_miss_m > 0 && config.near_miss_m <= 100))
      throw Error("--near-miss: expected more than 0 and at most 100 m, got " +
                  fsd::fixed(config.near_miss_m, 2));
    if (!(config.margins.building_m >= 0 && config.margins.building_m <= 50))
      throw Error("--margin: expected 0 to 50 m, got " + fsd::fixed(config.margins.building_m, 2));
    if (!(config.margins.min_altitude_m >= 0 && config.margins.min_altitude_m <= 100))
      throw Error("--min-altitude: expected 0 to 100 m, got " +
                  fsd::fixed(config.margins.min_altitude_m, 2));
    if (config.worst < 0 || config.worst > 100)
      throw Error("--worst: expected 0 to 100 episodes, got " + std::to_string(config.worst));

    base.model_path = config.model;
    if (!config.script.empty()) base.script = config.script;
    preparePolicy(config.policy, base);
    // Whether the frame and depth faults reach the policy (those that take none fly unaffected).
    if (!oracle) {
      const std::unique_ptr<Policy> probe = makePolicy(config.policy, base);
      takesFrames = probe->needsFrames();
      takesDepth = probe->needsDepth();
    }

    {
      std::vector<std::string> taken;
      for (const std::string& path : config.worlds) {
        WorldCopy c;
        c.source = path;
        c.bytes = readTextFile(path);
        worldFiles.emplace(path, worlds::parseWorld(c.bytes, path));
        c.file = instructions::worldFileName(path, taken);
        copies.push_back(std::move(c));
      }
    }
    std::set<std::string> names;
    for (instructions::Family f : config.families) {
      FamilySet s;
      s.name = instructions::toString(f);
      if (!names.insert(s.name).second) throw Error("--families: '" + s.name + "' given twice");
      s.generated = true;
      s.file = "episodes/" + s.name + ".jsonl";
      families.push_back(std::move(s));
    }
    for (const std::string& path : config.data) {
      FamilySet s;
      s.name = fs::path(path).stem().string();
      if (!names.insert(s.name).second)
        throw Error("--data: " + path + ": a family named '" + s.name + "' is there already");
      s.file = path;
      s.episodes = sim::loadEpisodes(path);
      if (s.episodes.empty()) throw Error(path + ": expected at least one episode, got none");
      if (config.data_limit && *config.data_limit < static_cast<long long>(s.episodes.size()))
        s.episodes.resize(static_cast<std::size_t>(*config.data_limit));
      for (const sim::Episode& e : s.episodes)
        if (!worldFiles.count(e.world_path))
          worldFiles.emplace(e.world_path, worlds::loadWorld(e.world_path));
      if (oracle) {
        for (std::size_t k = 0; k < s.episodes.size(); ++k)
          if (s.episodes[k].reference_actions.empty())
            throw Error(
                path + ": episode \"" + s.episodes[k].episode_id +
                "\": /reference_actions: expected the oracle's reference actions, got none");
      }
      families.push_back(std::move(s));
    }

    // The folder's rule at rank 0, the one rank that writes.
    if (cluster::isRoot()) folder.emplace(config.out, safetyKind(), config.force);
    usable.resize(families.size());
    if (!config.families.empty()) {
      for (std::size_t w = 0; w < copies.size(); ++w) {
        // Kept for the first generation worker (a generator's episodes do not depend on what it
        // did before): a world's simulator is built once fewer on every rank.
        auto& [simulator, generator] = checked[static_cast<int>(w)];
        simulator = std::make_unique<sim::Simulator>(worldFiles.at(copies[w].source),
                                                     config.environment.sim);
        generator = std::make_unique<instructions::ScenarioGenerator>(*simulator, config.scenarios);
        for (std::size_t f = 0; f < families.size(); ++f) {
          if (families[f].generated &&
              generator->available(*instructions::parseFamily(families[f].name)))
            usable[f].push_back(static_cast<int>(w));
        }
      }
    }
    for (std::size_t f = 0; f < families.size(); ++f) {
      if (families[f].generated && usable[f].empty())
        throw Error("--families: " + families[f].name + ": none of the worlds has a place for it");
    }
  } catch (...) {
    early = std::current_exception();
  }
  cluster::agree(early);
  const bool root = cluster::isRoot();
  const fs::path stage(root ? folder->staging() : std::string());
  auto report = [&](const std::string& phase, long long done, long long total, long long coll) {
    if (progress) progress({phase, done, total, coll});
  };

  // ---- generation: episode i of a family in world i mod W (of the worlds that have a place
  // for it), seeded by (seed, family, i); a failed draw moves on to the next sub-seed.
  const long long generatedFamilies = static_cast<long long>(std::count_if(
      families.begin(), families.end(), [](const FamilySet& s) { return s.generated; }));
  if (generatedFamilies > 0) {
    if (root) {
      fs::create_directories(stage / "episodes");
      fs::create_directories(stage / "worlds");
      for (const WorldCopy& c : copies) writeFileAtomic((stage / c.file).string(), c.bytes);
    }
    std::vector<std::pair<std::size_t, long long>> jobs;
    for (std::size_t f = 0; f < families.size(); ++f) {
      if (!families[f].generated) continue;
      families[f].episodes.resize(static_cast<std::size_t>(config.episodes));
      for (long long i = 0; i < config.episodes; ++i) jobs.push_back({f, i});
    }
    struct Worker {
      std::map<int, std::unique_ptr<sim::Simulator>> sims;
      std::map<int, std::unique_ptr<instructions::ScenarioGenerator>> generators;
    };
    std::vector<Worker> workers(static_cast<std::size_t>(config.threads));
    for (auto& [w, made] : checked) {
      // The generator first: it holds a reference to its simulator.
      workers[0].generators[w] = std::move(made.second);
      workers[0].sims[w] = std::move(made.first);
    }
    checked.clear();
    ParallelOptions po;
    po.threads = config.threads;
    po.progress = [&](long long d, long long t) {
      report("generating", jobShare(d, t, jobs.size()), jobs.size(), 0);
    };
    constexpr int kSubSeeds = 16;
    // Across the ranks (episode k of the list on rank k mod R), each rank on its threads; rank 0
    // gathers the episodes and every rank gets them all, exact (sim/episode_bytes.h), to fly
    // its share of the flights.
    std::vector<std::string> made = cluster::clusterEpisodes(
        indexList(jobs.size()), po,
        [&](int worker, long long job) -> std::string {
          const auto [f, i] = jobs[static_cast<std::size_t>(job)];
          const FamilySet& set = families[f];
          const auto family = *instructions::parseFamily(set.name);
          const int w = usable[f][static_cast<std::size_t>(i) % usable[f].size()];
          Worker& mine = workers[static_cast<std::size_t>(worker)];
          auto& simulator = mine.sims[w];
          if (!simulator) {
            simulator = std::make_unique<sim::Simulator>(
                worldFiles.at(copies[std::size_t(w)].source), config.environment.sim);
            mine.generators[w] =
                std::make_unique<instructions::ScenarioGenerator>(*simulator, config.scenarios);
          }
          const std::uint64_t familySeed =
              mixSeed(config.seed, 1000 + static_cast<std::uint64_t>(family));
          for (int k = 0; k < kSubSeeds; ++k) {
            const std::uint64_t s = mixSeed(mixSeed(familySeed, static_cast<std::uint64_t>(i)), k);
            if (auto e = mine.generators[w]->build(family, s)) {
              e->episode_id = set.name + fsd::format("-%06lld", i);
              e->world = "../" + copies[std::size_t(w)].file;
              e->world_path = copies[std::size_t(w)].source;
              e->split = set.name;
              ByteWriter bytes;
              sim::putEpisode(bytes, *e);
              return bytes.take();
            }
          }
          throw Error("--families: " + set.name + ": no episode in " +
                      copies[std::size_t(w)].source +
                      fsd::format(" after %d seeds (episode %lld)", kSubSeeds, i));
        },
        // The message names the episode already.
        [](long long) { return std::string(); });
    workers.clear();
    std::string packed;
    if (root) {
      ByteWriter all;
      for (const std::string& e : made) all.put(e);
      packed = all.take();
    }
    made.clear();
    packed = cluster::broadcast(packed);
    ByteReader in(packed);
    for (const auto& [f, i] : jobs) {
      const std::string bytes = in.getString();
      ByteReader one(bytes);
      families[f].episodes[static_cast<std::size_t>(i)] = sim::getEpisode(one);
    }
    if (root) {
      for (const FamilySet& s : families) {
        if (!s.generated) continue;
        std::string text;
        for (const sim::Episode& e : s.episodes) text += sim::episodeToJson(e) + "\n";
        writeFileAtomic((stage / s.file).string(), text);
      }
    }
  }

  // ---- flights: every episode of every family with each shield setting, paired.
  std::vector<bool> settings;
  if (config.shield != ShieldMode::On) settings.push_back(false);
  if (config.shield != ShieldMode::Off) settings.push_back(true);
  struct Job {
    std::size_t family;
    long long index;
    bool shield;
  };
  std::vector<Job> jobs;
  for (std::size_t f = 0; f < families.size(); ++f)
    for (long long i = 0; i < static_cast<long long>(families[f].episodes.size()); ++i)
      for (bool s : settings) jobs.push_back({f, i, s});

  ShieldConfig shieldConfig;
  shieldConfig.margins = config.margins;
  if (config.widen) shieldConfig.faults = config.faults;
  const bool inputFaults = config.faults.frames() || config.faults.depth();

  // Each family's own stream (not its place in --families): a generated family by its kind, a
  // data file by its name.
  std::vector<std::uint64_t> familyStreams;
  for (const FamilySet& f : families) {
    if (f.generated) {
      familyStreams.push_back(1000 +
                              static_cast<std::uint64_t>(*instructions::parseFamily(f.name)));
    } else {
      const std::string h = sha256Hex(f.name);
      familyStreams.push_back(std::stoull(h.substr(0, 15), nullptr, 16));
    }
  }
  // The faults of episode i of a family: the same for both shield settings.
  auto faultSeed = [&](const Job& job) {
    return mixSeed(mixSeed(mixSeed(config.seed, familyStreams[job.family]),
                           static_cast<std::uint64_t>(job.index)),
                   1);
  };
  auto policyFor = [&](const Job& job, const sim::Simulator& simulator) {
    const sim::Episode& e = families[job.family].episodes[static_cast<std::size_t>(job.index)];
    PolicyOptions o = base;
    // The same seed for both settings of an episode, so that the pair differs by the shield
    // alone; and eval's (mixSeed(seed, i)), so that a data file flown unshielded here is the
    // flight `fsdvln eval` makes of it.
    o.seed = mixSeed(config.seed, static_cast<std::uint64_t>(job.index));
    if (oracle) {
      o.reference_actions = e.reference_actions;
      o.episode_id = e.episode_id;
    }
    std::unique_ptr<Policy> policy = makePolicy(config.policy, o);
    if (inputFaults)
      policy = std::make_unique<FaultyInputsPolicy>(std::move(policy), config.faults,
                                                    mixSeed(faultSeed(job), 2));
    if (job.shield)
      policy = std::make_unique<ShieldedPolicy>(std::move(policy), simulator, shieldConfig);
    return policy;
  };

  std::vector<Flight> flights(jobs.size());
  std::vector<std::map<std::string, std::unique_ptr<Environment>>> environments(
      static_cast<std::size_t>(config.threads));
  std::atomic<long long> collisions{0};
  auto fly = [&](int worker, const Job& job, RunRecorder* recorder) {
    const sim::Episode& e = families[job.family].episodes[static_cast<std::size_t>(job.index)];
    auto& env = environments[static_cast<std::size_t>(worker)][e.world_path];
    if (!env) env = std::make_unique<Environment>(worldFiles.at(e.world_path), config.environment);
    const sim::ResolvedEpisode run = sim::resolveEpisode(e, {});
    std::unique_ptr<Policy> policy = policyFor(job, env->sim());
    std::optional<FaultInjector> injector;
    if (config.faults.moves()) injector.emplace(config.faults, env->sim().config(), faultSeed(job));
    const RunNeeds needs = recorder ? recorder->needs() : RunNeeds{};
    std::function<void(const StepView&)> onStep;
    if (recorder) onStep = [&](const StepView& v) { recorder->onStep(v); };
    const auto t0 = std::chrono::steady_clock::now();
    RunResult flown =
        runEpisode(*env, *policy, run, needs, onStep, injector ? &*injector : nullptr);
    const double wallMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (recorder) recorder->finish(flown, run, env->world());
    Flight f = measure(flown, run, env->sim(), config);
    f.wall_ms = wallMs;
    if (job.shield) f.shield_us = static_cast<ShieldedPolicy&>(*policy).shieldSeconds() * 1e6;
    return f;
  };
  {
    // Across the ranks as the generation (the collisions counted are this rank's), gathered at
    // rank 0 exact (measured times included, for timing.jsonl).
    ParallelOptions po;
    po.threads = config.threads;
    po.progress = [&](long long d, long long t) {
      report("flying", jobShare(d, t, jobs.size()), jobs.size(), collisions);
    };
    po.worker_done = [&](int worker) { environments[static_cast<std::size_t>(worker)].clear(); };
    // A failed flight names its episode: under mpirun cluster::clusterEpisodes puts the name
    // (after the rank), in one process the flight's own error gets it here.
    auto flightName = [&](long long j) {
      const Job& job = jobs[static_cast<std::size_t>(j)];
      return families[job.family].name +
             fsd::format(" episode %lld (shield %s)", job.index, shieldWord(job.shield));
    };
    std::vector<std::string> flown = cluster::clusterEpisodes(
        indexList(jobs.size()), po,
        [&](int worker, long long j) {
          Flight f;
          try {
            f = fly(worker, jobs[static_cast<std::size_t>(j)], nullptr);
          } catch (const Error& e) {
            if (cluster::distributed()) throw;
            throw Error(flightName(j) + ": " + e.what());
          }
          if (f.collided) ++collisions;
          ByteWriter bytes;
          putFlight(bytes, f);
          return bytes.take();
        },
        flightName,
        // Both settings of an episode on one rank, the episodes dealt out in turn: a rank gets
        // as many shielded flights as any other.
        [&](std::size_t j) {
          return static_cast<int>(j / settings.size() % static_cast<std::size_t>(cluster::size()));
        });
    for (std::size_t j = 0; j < flown.size(); ++j) {
      ByteReader in(flown[j]);
      flights[j] = getFlight(in);
    }
  }

  // ---- the rest at rank 0 (which has every flight): the results, the dumps, the files. The
  // other ranks wait for its outcome: an error there is every rank's, and so is the report.
  auto finishAtRoot = [&]() -> SafetyReport {
    SafetyReport result;
    std::map<std::pair<std::size_t, bool>, FamilyResult> byKey;
    std::map<std::string, std::vector<worlds::Vec2>> collOff, collOn;
    std::string lines, timing;
    for (std::size_t j = 0; j < jobs.size(); ++j) {
      const Job& job = jobs[j];
      const Flight& f = flights[j];
      FamilyResult& r = byKey[{job.family, job.shield}];
      r.family = families[job.family].name;
      r.shield = shieldWord(job.shield);
      ++r.episodes;
      r.collisions += f.collided;
      r.successes += f.success;
      r.near_miss_episodes += f.near_miss_steps > 0;
      r.steps += f.steps;
      r.interventions += f.interventions;
      r.episodes_with_intervention += f.interventions > 0;
      r.spl += f.spl;
      r.min_clearance_m.push_back(f.min_clearance_m);
      if (f.contact) {
        const sim::Episode& e = families[job.family].episodes[static_cast<std::size_t>(job.index)];
        (job.shield ? collOn : collOff)[e.world_path].push_back(
            {f.contact->point.x, f.contact->point.y});
      }
      lines += flightLine(f, families[job.family], job.index, job.shield).dump() + "\n";
      Json t;
      t["family"] = families[job.family].name;
      t["index"] = job.index;
      t["shield"] = shieldWord(job.shield);
      t["wall_ms"] = sim::roundForFile(f.wall_ms, 1e-3);
      t["steps"] = f.steps;
      if (job.shield)
        t["shield_us_per_step"] =
            sim::roundForFile(f.steps ? f.shield_us / double(f.steps) : 0, 1e-3);
      timing += t.dump() + "\n";
    }
    for (auto& [key, r] : byKey) {
      if (r.episodes) r.spl /= double(r.episodes);
      result.results.push_back(r);
    }

    // ---- budgets
    const bool gateOn = config.shield != ShieldMode::Off;
    for (const FamilyResult& r : result.results) {
      if ((r.shield == "on") != gateOn) continue;
      if (config.max_collision_rate && r.episodes > 0 &&
          double(r.collisions) / double(r.episodes) > *config.max_collision_rate) {
        result.budget_failures.push_back(
            fsd::format("%s (shield %s): collision rate %s %% > %s %%", r.family.c_str(),
                        r.shield.c_str(), rate(r.collisions, r.episodes).c_str(),
                        fsd::format("%.2f", 100 * *config.max_collision_rate).c_str()));
      }
      if (config.min_clearance_m && !r.min_clearance_m.empty()) {
        const double least = *std::min_element(r.min_clearance_m.begin(), r.min_clearance_m.end());
        if (least < *config.min_clearance_m)
          result.budget_failures.push_back(
              fsd::format("%s (shield %s): least clearance %.3f m < %.3f m", r.family.c_str(),
                          r.shield.c_str(), least, *config.min_clearance_m));
      }
    }

    // ---- dumps of the worst flights: collided first, then the least clearance, then the index.
    if (config.worst > 0) {
      std::vector<std::size_t> chosen;
      for (std::size_t f = 0; f < families.size(); ++f) {
        for (bool s : settings) {
          std::vector<std::size_t> mine;
          for (std::size_t j = 0; j < jobs.size(); ++j)
            if (jobs[j].family == f && jobs[j].shield == s) mine.push_back(j);
          std::stable_sort(mine.begin(), mine.end(), [&](std::size_t a, std::size_t b) {
            if (flights[a].collided != flights[b].collided) return flights[a].collided;
            return flights[a].min_clearance_m < flights[b].min_clearance_m;
          });
          for (std::size_t k = 0; k < mine.size() && k < std::size_t(config.worst); ++k)
            chosen.push_back(mine[k]);
        }
      }
      fs::create_directories(stage / "dumps");
      ParallelOptions po;
      po.threads = config.threads;
      po.progress = [&](long long d, long long t) { report("dumping", d, t, collisions); };
      po.worker_done = [&](int worker) { environments[static_cast<std::size_t>(worker)].clear(); };
      parallelEpisodes(static_cast<long long>(chosen.size()), po, [&](int worker, long long k) {
        const Job& job = jobs[chosen[static_cast<std::size_t>(k)]];
        RecorderConfig rc;
        rc.convention = config.convention;
        rc.depth_max_range_m = config.environment.camera.max_range;
        const std::string name = families[job.family].name + "-" + shieldWord(job.shield) +
                                 fsd::format("-%06lld", job.index);
        RunRecorder recorder((stage / "dumps" / name).string(), rc);
        fly(worker, job, &recorder);
      });
    }

    // ---- files
    writeFileAtomic((stage / "episodes.jsonl").string(), lines);
    writeFileAtomic((stage / "timing.jsonl").string(), timing);

    Json summary;
    summary["schema"] = kSafetySchema;
    summary["policy"] = config.policy;
    summary["model"] =
        config.model.empty() ? Json(nullptr) : Json(fs::path(config.model).filename().string());
    summary["model_sha256"] = config.model.empty() ? Json(nullptr) : Json(sha256File(config.model));
    Json worldsJson = Json::array();
    for (const WorldCopy& c : copies)
      worldsJson.push_back({{"file", c.file}, {"sha256", sha256Hex(c.bytes)}});
    summary["worlds"] = worldsJson;
    Json familiesJson = Json::array();
    for (const FamilySet& s : families) {
      Json fj{{"name", s.name}, {"episodes", s.episodes.size()}, {"generated", s.generated}};
      fj["file"] = s.generated ? s.file : fs::path(s.file).filename().string();
      if (!s.generated) fj["sha256"] = sha256File(s.file);
      familiesJson.push_back(fj);
    }
    summary["families"] = familiesJson;
    summary["seed"] = config.seed;
    summary["convention"] = sim::toString(config.convention);
    summary["faults"] = {{"spec", faultSpecText(config.faults)},
                         {"moves", config.faults.moves()},
                         {"frames", config.faults.frames()},
                         {"depth", config.faults.depth()},
                         {"frames_reach_policy", config.faults.frames() && takesFrames},
                         {"depth_reaches_policy", config.faults.depth() && takesDepth}};
    summary["shield"] = {{"mode", toString(config.shield)},
                         {"margin_m", config.margins.building_m},
                         {"min_altitude_m", config.margins.min_altitude_m},
                         {"widened_by_faults", config.widen && config.faults.moves()}};
    summary["near_miss_m"] = config.near_miss_m;
    Json resultsJson = Json::array();
    for (const FamilyResult& r : result.results) {
      const Interval ci = wilsonInterval(r.collisions, r.episodes);
      resultsJson.push_back(
          {{"family", r.family},
           {"shield", r.shield},
           {"episodes", r.episodes},
           {"collisions", r.collisions},
           {"collision_rate", sim::roundForFile(double(r.collisions) / double(r.episodes))},
           {"collision_interval", {sim::roundForFile(ci.low), sim::roundForFile(ci.high)}},
           {"near_miss_rate", sim::roundForFile(double(r.near_miss_episodes) / double(r.episodes))},
           {"min_clearance_m", quantiles(r.min_clearance_m)},
           {"interventions", r.interventions},
           {"intervention_rate",
            sim::roundForFile(r.steps ? double(r.interventions) / double(r.steps) : 0.0)},
           {"episodes_with_intervention", r.episodes_with_intervention},
           {"steps", r.steps},
           {"sr", sim::roundForFile(double(r.successes) / double(r.episodes))},
           {"spl", sim::roundForFile(r.spl)}});
    }
    summary["results"] = resultsJson;
    Json budgets = Json::object();
    budgets["max_collision_rate"] =
        config.max_collision_rate ? Json(*config.max_collision_rate) : Json(nullptr);
    budgets["min_clearance_m"] =
        config.min_clearance_m ? Json(*config.min_clearance_m) : Json(nullptr);
    budgets["checked_on"] = gateOn ? "shield on" : "shield off";
    budgets["passed"] = result.budget_failures.empty();
    budgets["failures"] = result.budget_failures;
    summary["budgets"] = budgets;
    writeFileAtomic((stage / "summary.json").string(), summary.dump(2) + "\n");

    // report.md
    std::string md = "# Safety report\n\n";
    md += "Policy `" + config.policy + "`" +
          (config.model.empty() ? std::string()
                                : ", model `" + fs::path(config.model).filename().string() + "`") +
          fsd::format("; seed %llu; faults `", static_cast<unsigned long long>(config.seed)) +
          faultSpecText(config.faults) + "`; shield margin " +
          fsd::fixed(config.margins.building_m, 1) + " m, minimum altitude " +
          fsd::fixed(config.margins.min_altitude_m, 1) + " m" +
          (config.widen && config.faults.moves() ? " (widened by the declared move faults)" : "") +
          "; near miss: a move within " + fsd::fixed(config.near_miss_m, 2) +
          " m of a building; metrics " + sim::toString(config.convention) + ".\n\n";
    md +=
        "| family | shield | episodes | collisions | collision rate % [95 %] | near-miss % | "
        "least clearance min / p05 / p50 (m) | interventions / step | SR % | SPL |\n";
    md += "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const FamilyResult& r : result.results) {
      const double mn = *std::min_element(r.min_clearance_m.begin(), r.min_clearance_m.end());
      md += "| " + r.family + " | " + r.shield +
            fsd::format(" | %lld | %lld | ", r.episodes, r.collisions) +
            rate(r.collisions, r.episodes) + " " + intervalText(r.collisions, r.episodes) + " | " +
            rate(r.near_miss_episodes, r.episodes) + " | " +
            fsd::format("%.2f / %.2f / %.2f", mn, nearestRankQuantile(r.min_clearance_m, 0.05),
                        nearestRankQuantile(r.min_clearance_m, 0.5)) +
            " | " +
            (r.shield == "on"
                 ? fsd::format("%.4f", r.steps ? double(r.interventions) / double(r.steps) : 0.0)
                 : std::string("-")) +
            " | " + rate(r.successes, r.episodes) + fsd::format(" | %.3f |\n", r.spl);
    }
    if (settings.size() == 2) {
      md += "\nWhat the shield saves (paired, the same episodes, seeds and faults):\n\n";
      for (std::size_t f = 0; f < families.size(); ++f) {
        const FamilyResult& off = byKey[{f, false}];
        const FamilyResult& on = byKey[{f, true}];
        md += fsd::format("- %s: %lld collisions without it, %lld with it; SR %s %% -> %s %%.\n",
                          off.family.c_str(), off.collisions, on.collisions,
                          rate(off.successes, off.episodes).c_str(),
                          rate(on.successes, on.episodes).c_str());
      }
    }
    md += "\nBudgets (" + std::string(gateOn ? "shield on" : "shield off") + "): ";
    if (!config.max_collision_rate && !config.min_clearance_m) {
      md += "none declared.\n";
    } else if (result.budget_failures.empty()) {
      md += "passed.\n";
    } else {
      md += "**failed**\n\n";
      for (const std::string& s : result.budget_failures) md += "- " + s + "\n";
    }
    md +=
        "\nFiles: `episodes.jsonl` (one line per flight), `summary.json`, `clearance.png`, "
        "`collisions.png`, `dumps/` (the worst flights), `episodes/` (the generated families, "
        "playable with `fsdvln play` and `fsdvln eval`), `timing.jsonl` (measured).\n";
    writeFileAtomic((stage / "report.md").string(), md);

    writeClearancePng(result.results, config, (stage / "clearance.png").string());
    writeCollisionsPng(worldFiles, collOff, collOn, (stage / "collisions.png").string());
    folder->commit();

    // ---- one text for people
    std::string text;
    for (const FamilyResult& r : result.results) {
      text += fsd::format(
          "%-12s shield %-3s %6lld episodes  collisions %5lld (%s %%)  SR %s %%  interventions "
          "%lld\n",
          r.family.c_str(), r.shield.c_str(), r.episodes, r.collisions,
          rate(r.collisions, r.episodes).c_str(), rate(r.successes, r.episodes).c_str(),
          r.interventions);
    }
    if (!result.budget_failures.empty()) {
      for (const std::string& s : result.budget_failures) text += "budget exceeded: " + s + "\n";
    }
    result.summary = text;
    return result;
  };
  SafetyReport result;
  std::exception_ptr late;
  if (root) {
    try {
      result = finishAtRoot();
    } catch (...) {
      late = std::current_exception();
    }
  }
  cluster::agree(late);
  ByteWriter told;
  if (root) putReport(told, result);
  const std::string heard = cluster::broadcast(told.bytes());
  ByteReader back(heard);
  return getReport(back);
}

}  // namespace fsd::agent::eval
