// `dataset verify`: every reference replayed through Simulator::step with the manifest's
// simulator configuration; a pose more than 1e-3 m or 1e-3 deg off its reference_path entry is
// a mismatch, a collision or an end outside the goal radius a failure.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>

#include "instructions/dataset.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "worlds/world_json.h"

namespace fsd::instructions {

namespace fs = std::filesystem;

namespace {

constexpr double kPositionTolerance = 1e-3;
constexpr double kYawTolerance = 1e-3;
constexpr std::size_t kFailuresShown = 10;

sim::Simulator::Config readSimulatorConfig(const std::string& manifest_path) {
  const json::Json doc = json::parse(readTextFile(manifest_path), manifest_path);
  json::ObjectReader r(manifest_path, doc, "");
  const json::Json& schema = r.require("schema", std::string("\"") + kManifestSchema + "\"");
  if (schema != kManifestSchema) {
    json::failValue(manifest_path, "/schema", std::string("\"") + kManifestSchema + "\"", schema);
  }
  sim::Simulator::Config c;
  const json::Json& s = r.require("simulator", "an object");
  json::ObjectReader sr(manifest_path, s, "/simulator");
  c.uav_radius = sr.positive("uav_radius");
  c.horizontal_speed = sr.positive("horizontal_speed");
  c.vertical_speed = sr.positive("vertical_speed");
  c.yaw_rate_deg = sr.positive("yaw_rate_deg");
  c.contact_margin = sr.optionalNumber("contact_margin").value_or(c.contact_margin);
  c.octree_resolution = sr.optionalNumber("octree_resolution").value_or(c.octree_resolution);
  return c;  // the other fields are the build's record, not needed to replay
}

struct Outcome {
  bool success = false, collided = false, mismatch = false;
  double position_error = 0, yaw_error = 0;
  std::string failure;
};

Outcome replay(sim::Simulator& simulator, const sim::Episode& e) {
  Outcome o;
  auto fail = [&](const std::string& why) {
    if (o.failure.empty()) o.failure = e.episode_id + ": " + why;
  };
  if (e.reference_actions.empty() || e.reference_actions.back() != sim::Action::Stop) {
    fail("reference_actions do not end with stop");
    return o;
  }
  const sim::StepRecord* r = &simulator.reset(e);
  std::size_t k = 0;
  auto compare = [&](const sim::StepRecord& rec) {
    if (k >= e.reference_path.size()) {
      o.mismatch = true;
      fail("more poses than reference_path entries");
      return;
    }
    const sim::FilePose& ref = e.reference_path[k++];
    const double dp = norm(rec.position - ref.position);
    const double dy = std::abs(worlds::wrapDeg(rec.yaw_deg - ref.yaw_deg));
    o.position_error = std::max(o.position_error, dp);
    o.yaw_error = std::max(o.yaw_error, dy);
    if (dp > kPositionTolerance || dy > kYawTolerance) {
      o.mismatch = true;
      char buf[160];
      std::snprintf(buf, sizeof buf, "pose %zu is %.6f m / %.6f deg off its reference", k - 1, dp, dy);
      fail(buf);
    }
  };
  if (!e.reference_path.empty()) compare(*r);
  for (sim::Action a : e.reference_actions) {
    if (simulator.done()) break;
    r = &simulator.step(a);
    if (r->collided) {
      o.collided = true;
      fail(std::string("collision at step ") + std::to_string(r->step) + " with " +
           (r->contact ? r->contact->building : std::string("?")));
    }
    if (a != sim::Action::Stop && !e.reference_path.empty()) compare(*r);
  }
  const sim::StepRecord& last = simulator.last();
  const double ne = norm(last.position - e.goal.position);
  o.success = last.reason == sim::EndReason::Stop && !o.collided && ne <= e.goal.radius_m;
  if (!o.success && o.failure.empty()) {
    const char* why = sim::endReasonName(last.reason);
    char buf[160];
    std::snprintf(buf, sizeof buf, "ended by %s %.2f m from the goal (radius %.1f m)", why ? why : "nothing",
                  ne, e.goal.radius_m);
    fail(buf);
  }
  if (!e.reference_path.empty() && k != e.reference_path.size() && !o.mismatch) {
    o.mismatch = true;
    fail("fewer poses than reference_path entries");
  }
  return o;
}

}  // namespace

std::vector<SplitVerification> verifyDataset(const std::string& dir, const std::optional<std::string>& split,
                                             int threads, const ProgressFn& progress) {
  const fs::path root(dir);
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw Error(dir + ": expected a data set folder, got no such folder");
  const std::string manifest = (root / "manifest.json").string();
  if (!fs::exists(manifest, ec)) throw Error(manifest + ": cannot open: no such file (not a data set folder?)");
  const sim::Simulator::Config sim_config = readSimulatorConfig(manifest);

  std::vector<std::string> names;
  if (split) {
    if (std::find(std::begin(kSplitNames), std::end(kSplitNames), *split) == std::end(kSplitNames)) {
      throw Error("--split: expected one of train, val_seen, val_unseen, got \"" + *split + "\"");
    }
    names.push_back(*split);
  } else {
    for (const char* s : kSplitNames) {
      if (fs::exists(root / (std::string(s) + ".jsonl"), ec)) names.push_back(s);
    }
  }

  std::vector<SplitVerification> out;
  std::vector<std::vector<sim::Episode>> episodes;
  long long total = 0;
  for (const std::string& name : names) {
    episodes.push_back(sim::loadEpisodes((root / (name + ".jsonl")).string()));
    total += static_cast<long long>(episodes.back().size());
  }
  std::atomic<long long> done{0};
  for (std::size_t si = 0; si < names.size(); ++si) {
    const auto& eps = episodes[si];
    std::vector<Outcome> outcomes(eps.size());
    std::atomic<std::size_t> next{0};
    std::mutex mutex;
    std::string error;
    auto worker = [&] {
      std::string current;
      std::unique_ptr<sim::Simulator> simulator;
      while (true) {
        const std::size_t i = next++;
        if (i >= eps.size()) break;
        try {
          if (eps[i].world_path != current) {
            simulator.reset();
            simulator = std::make_unique<sim::Simulator>(worlds::loadWorld(eps[i].world_path), sim_config);
            current = eps[i].world_path;
          }
          outcomes[i] = replay(*simulator, eps[i]);
        } catch (const std::exception& ex) {
          std::lock_guard<std::mutex> lock(mutex);
          if (error.empty()) error = ex.what();
          next = eps.size();
        }
        ++done;
      }
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < std::max(1, threads); ++t) pool.emplace_back(worker);
    for (int tick = 0; progress && done < total && next < eps.size(); ++tick) {
      if (tick % 5 == 0) progress(done, total);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    for (auto& th : pool) th.join();
    if (!error.empty()) throw Error(error);
    SplitVerification v;
    v.split = names[si];
    v.episodes = static_cast<long long>(eps.size());
    for (const Outcome& o : outcomes) {
      v.successes += o.success;
      v.collisions += o.collided;
      v.mismatches += o.mismatch;
      v.failed += !o.success || o.collided || o.mismatch;
      v.max_position_error_m = std::max(v.max_position_error_m, o.position_error);
      v.max_yaw_error_deg = std::max(v.max_yaw_error_deg, o.yaw_error);
      if (!o.failure.empty() && v.failures.size() < kFailuresShown) v.failures.push_back(o.failure);
    }
    out.push_back(v);
  }
  if (progress) progress(total, total);
  return out;
}

std::string verificationText(const std::vector<SplitVerification>& splits) {
  std::string s;
  char line[256];
  std::snprintf(line, sizeof line, "%-11s %9s %8s %10s %10s %14s %12s\n", "split", "episodes", "SR %",
                "collisions", "mismatches", "max pos err m", "max yaw err");
  s += line;
  for (const SplitVerification& v : splits) {
    const double sr = v.episodes ? 100.0 * static_cast<double>(v.successes) / static_cast<double>(v.episodes) : 0;
    std::snprintf(line, sizeof line, "%-11s %9lld %8.2f %10lld %10lld %14.2e %12.2e\n", v.split.c_str(), v.episodes,
                  sr, v.collisions, v.mismatches, v.max_position_error_m, v.max_yaw_error_deg);
    s += line;
  }
  for (const SplitVerification& v : splits) {
    for (const std::string& f : v.failures) s += "  " + v.split + ": " + f + "\n";
  }
  return s;
}

}  // namespace fsd::instructions
