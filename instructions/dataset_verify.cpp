// `dataset verify`: every reference replayed through Simulator::step with the manifest's
// simulator configuration; a pose more than 1e-3 m or 1e-3 deg off its reference_path entry is
// a mismatch, a collision or an end outside the goal radius a failure.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "core/error.h"
#include "core/parallel.h"
#include "core/table.h"
#include "core/text.h"
#include "instructions/dataset.h"
#include "instructions/detail/manifest.h"
#include "worlds/world_json.h"

namespace fsd::instructions {

namespace fs = std::filesystem;

namespace {

constexpr double kPositionTolerance = 1e-3;
constexpr double kYawTolerance = 1e-3;
constexpr std::size_t kFailuresShown = 10;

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
      std::snprintf(buf, sizeof buf, "pose %zu is %.6f m / %.6f deg off its reference", k - 1, dp,
                    dy);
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
    const char* why = sim::toString(last.reason);
    char buf[160];
    std::snprintf(buf, sizeof buf, "ended by %s %.2f m from the goal (radius %.1f m)",
                  why ? why : "nothing", ne, e.goal.radius_m);
    fail(buf);
  }
  if (!e.reference_path.empty() && k != e.reference_path.size() && !o.mismatch) {
    o.mismatch = true;
    fail("fewer poses than reference_path entries");
  }
  return o;
}

}  // namespace

std::vector<SplitVerification> verifyDataset(const std::string& dir,
                                             const std::optional<std::string>& split, int threads,
                                             const ProgressFn& progress) {
  const fs::path root(dir);
  std::error_code ec;
  if (!fs::is_directory(root, ec)) {
    throw Error(dir + ": expected a data set folder, got no such folder");
  }
  const std::string manifest = (root / "manifest.json").string();
  if (!fs::exists(manifest, ec)) {
    throw Error(manifest + ": cannot open: no such file (not a data set folder?)");
  }
  const detail::Manifest m = detail::readManifest(manifest, true);
  const sim::Simulator::Config sim_config = *m.simulator;

  // Every split the manifest names is checked (or the one asked for): a deleted or emptied split
  // file is a failure, never a split quietly left out.
  std::vector<const detail::ManifestSplit*> chosen;
  if (split) {
    if (std::find(std::begin(kSplitNames), std::end(kSplitNames), *split) ==
        std::end(kSplitNames)) {
      throw Error("--split: expected one of train, val_seen, val_unseen, got \"" + *split + "\"");
    }
    const detail::ManifestSplit* s = detail::findSplit(m, *split);
    if (!s) {
      throw Error(manifest + ": /splits: expected the split " + *split +
                  " that --split names, got none");
    }
    chosen.push_back(s);
  } else {
    for (const detail::ManifestSplit& s : m.splits) chosen.push_back(&s);
  }

  // One pool over every split's episodes, in split order, so that an error names the first
  // failing episode of the first split that has one.
  std::vector<std::vector<sim::Episode>> episodes;
  std::vector<std::vector<Outcome>> outcomes;
  std::vector<std::pair<std::size_t, std::size_t>> jobs;  // split, episode
  for (const detail::ManifestSplit* s : chosen) {
    if (!fs::exists(s->file, ec)) {
      throw Error(s->file + ": cannot open: no such file (the manifest's split " + s->name +
                  " of " + detail::episodeCount(s->episodes) + ")");
    }
    episodes.push_back(sim::loadEpisodes(s->file));
    const long long count = static_cast<long long>(episodes.back().size());
    if (count != s->episodes) {
      throw Error(s->file + ": expected " + detail::episodeCount(s->episodes) + " (" + manifest +
                  ": " + s->pointer + "), got " + std::to_string(count));
    }
    outcomes.emplace_back(episodes.back().size());
    for (std::size_t i = 0; i < episodes.back().size(); ++i) {
      jobs.push_back({episodes.size() - 1, i});
    }
  }
  if (jobs.empty()) {
    throw Error(dir + ": expected episodes to verify, got none (every split checked is empty)");
  }
  const long long total = static_cast<long long>(jobs.size());
  // Per thread, the simulator of the world it last replayed in.
  struct Worker {
    std::string world;
    std::unique_ptr<sim::Simulator> simulator;
  };
  ParallelOptions options;
  options.threads = std::max(1, threads);
  options.progress = progress;
  std::vector<Worker> workers(static_cast<std::size_t>(options.threads));
  parallelEpisodes(total, options, [&](int t, long long j) {
    Worker& w = workers[static_cast<std::size_t>(t)];
    const auto [si, i] = jobs[static_cast<std::size_t>(j)];
    const sim::Episode& e = episodes[si][i];
    if (e.world_path != w.world) {
      w.simulator.reset();
      w.simulator = std::make_unique<sim::Simulator>(worlds::loadWorld(e.world_path), sim_config);
      w.world = e.world_path;
    }
    outcomes[si][i] = replay(*w.simulator, e);
  });
  if (progress) progress(total, total);

  std::vector<SplitVerification> out;
  for (std::size_t si = 0; si < chosen.size(); ++si) {
    SplitVerification v;
    v.split = chosen[si]->name;
    v.episodes = static_cast<long long>(episodes[si].size());
    for (const Outcome& o : outcomes[si]) {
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
  return out;
}

std::string verificationText(const std::vector<SplitVerification>& splits) {
  using Align = Table::Align;
  // The minimum widths keep the columns where `dataset verify` has always printed them.
  Table table({{"split", Align::Left, 11},
               {"episodes", Align::Right, 9},
               {"SR %", Align::Right, 8},
               {"collisions", Align::Right, 10},
               {"mismatches", Align::Right, 10},
               {"max pos err m", Align::Right, 14},
               {"max yaw err", Align::Right, 12}});
  for (const SplitVerification& v : splits) {
    const double sr =
        v.episodes ? 100.0 * static_cast<double>(v.successes) / static_cast<double>(v.episodes) : 0;
    table.addRow({printable(v.split), std::to_string(v.episodes), fixed(sr, 2),
                  std::to_string(v.collisions), std::to_string(v.mismatches),
                  format("%.2e", v.max_position_error_m), format("%.2e", v.max_yaw_error_deg)});
  }
  std::string s = table.text();
  for (const SplitVerification& v : splits) {
    // Ids and building names come from files: a newline in one must not forge a line.
    for (const std::string& f : v.failures) s += "  " + printable(v.split + ": " + f) + "\n";
  }
  return s;
}

}  // namespace fsd::instructions
