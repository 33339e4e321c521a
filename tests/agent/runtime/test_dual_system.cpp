// The dual-system runtime: lockstep and virtual reproduce themselves byte for byte, virtual with
// zero latencies is lockstep, the declared schedule's staleness, async keeps the UAV flying
// while the slow system is slow, fresh waits for the waypoint's own VL_sf, and every way out
// (stop, collision, cancel) joins the threads. Tests tagged [threads] fly with blank frames (no
// GL), so that the ThreadSanitizer build (label tsan) runs them without llvmpipe.
#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <map>

#include "agent/model/fsd_model.h"
#include "agent/runtime/dual_system.h"
#include "agent/runtime/environment.h"
#include "core/error.h"
#include "core/random.h"
#include "instructions/dataset.h"
#include "sim/episode.h"
#include "sim/step_record.h"
#include "support/support.h"
#include "worlds/world_json.h"

using namespace fsd;
using namespace fsd::agent;
using fsd::test::exampleWorld;
using fsd::test::TempDir;

namespace {

const std::string& dataset() {
  static const TempDir folder("dual-ds", false);
  static const std::string dir = [] {
    instructions::DatasetConfig c;
    c.worlds = {exampleWorld("demo")};
    c.episodes = 12;
    c.seed = 5;
    c.out = folder.str();
    instructions::buildDataset(c);
    return folder.str();
  }();
  return dir;
}

// A small untrained model with its weights shaken, so that what it sees changes what it does.
std::shared_ptr<const model::FsdModel> shakenModel(int horizon = 1, double shake = 0.3) {
  model::Config c;
  c.slow.dim = 32;
  c.slow.heads = 2;
  c.slow.mlp_hidden = 64;
  c.slow.text_blocks = 1;
  c.slow.fusion_blocks = 1;
  c.slow.queries = 4;
  c.slow.image_size = 32;
  c.slow.patch = 16;
  c.fast.dim = 32;
  c.fast.heads = 2;
  c.fast.mlp_hidden = 64;
  c.fast.blocks = 2;
  c.fast.freq_dim = 32;
  c.fast.history = 4;
  c.fast.horizon = horizon;
  auto m = std::make_shared<model::FsdModel>(
      model::FsdModel::initialized(c, instructions::Tokenizer::load(dataset() + "/vocab.json"), 4));
  Rng rng(9);
  for (const auto& np : m->net.params()) {
    auto& v = np.param->value;
    for (Eigen::Index i = 0; i < v.size(); ++i) v.data()[i] += float(shake * rng.normalPaired());
  }
  return m;
}

sim::ResolvedEpisode episode(int index, int maxSteps = 16) {
  sim::EpisodeOverrides o;
  o.max_steps = maxSteps;
  return sim::resolveEpisode(sim::loadEpisode(dataset() + "/train.jsonl", index), o);
}

RunResult fly(const DualSystemConfig& c, int index = 0, int horizon = 1, int maxSteps = 16,
              const std::function<void(const StepView&)>& onStep = {}) {
  // H = 1: the shipped model (it turns, climbs and stops; an untrained one flies straight on);
  // H = 2: an untrained one.
  static std::map<int, std::shared_ptr<const model::FsdModel>> models;
  if (!models[horizon])
    models[horizon] = horizon == 1
                          ? std::make_shared<const model::FsdModel>(model::FsdModel::load(
                                std::string(FSDVLN_SOURCE_DIR) + "/models/fsd-default.safetensors"))
                          : shakenModel(horizon, 0.05);
  const sim::ResolvedEpisode ep = episode(index, maxSteps);
  Environment env(worlds::loadWorld(ep.episode.world_path));
  return runDualSystem(env, models[horizon], ep, c, {}, onStep);
}

std::string recordsText(const RunResult& r, bool withDecision = true) {
  std::string out;
  for (sim::StepRecord s : r.steps) {
    if (!withDecision) s.decision_ms.reset();
    out += sim::stepRecordJson(s) + "\n";
  }
  return out;
}

DualSystemConfig mode(DualMode m, bool blank = false) {
  DualSystemConfig c;
  c.mode = m;
  c.seed = 11;
  c.blank_frames = blank;
  return c;
}

}  // namespace

TEST_CASE("the dual-system modes by name, and configs out of range", "[dual]") {
  CHECK(parseDualMode("async") == DualMode::Async);
  CHECK(parseDualMode("lockstep") == DualMode::Lockstep);
  CHECK(parseDualMode("virtual") == DualMode::Virtual);
  CHECK_FALSE(parseDualMode("sync"));
  DualSystemConfig c;
  c.time_scale = 0;
  CHECK_THROWS_WITH(checkDualSystemConfig(c), Catch::Contains("time_scale"));
  c = {};
  c.slow_ms = -1;
  CHECK_THROWS_WITH(checkDualSystemConfig(c), Catch::Contains("slow_ms"));
  c = {};
  c.fast_pass_ms = std::nan("");
  CHECK_THROWS_WITH(checkDualSystemConfig(c), Catch::Contains("fast_pass_ms"));
}

TEST_CASE("lockstep reproduces itself, decides on the waypoint's own frame, never hovers",
          "[gl][dual]") {
  const RunResult a = fly(mode(DualMode::Lockstep)), b = fly(mode(DualMode::Lockstep));
  REQUIRE(a.steps.size() > 3);
  CHECK_FALSE(a.decisions_in_records);
  CHECK(recordsText(a, false) == recordsText(b, false));
  for (std::size_t i = 1; i < a.steps.size(); ++i) {
    CHECK(a.steps[i].vlsf_version == static_cast<long long>(i));  // one frame per waypoint
    CHECK(a.steps[i].vlsf_age_steps == 0);
    CHECK(a.steps[i].hover_s == 0.0);
    REQUIRE(a.steps[i].decision_ms);  // measured, for timing.jsonl
  }
  CHECK(a.timing.size() == a.steps.size() - 1);
}

TEST_CASE("virtual with zero latencies is the lockstep run", "[gl][dual]") {
  DualSystemConfig v = mode(DualMode::Virtual);
  v.slow_ms = 0;
  v.fast_pass_ms = 0;
  for (int index : {0, 3}) {
    const RunResult l = fly(mode(DualMode::Lockstep), index), z = fly(v, index);
    CHECK(recordsText(l, false) == recordsText(z, false));
  }
}

TEST_CASE(
    "virtual reproduces itself, and decisions after step 0 use the previous waypoint's VL_sf "
    "and cost the UAV nothing",
    "[gl][dual]") {
  DualSystemConfig v = mode(DualMode::Virtual);
  v.slow_ms = 5;
  v.fast_pass_ms = 2;
  const RunResult a = fly(v, 1), b = fly(v, 1);
  CHECK(a.decisions_in_records);
  CHECK(recordsText(a) == recordsText(b));
  REQUIRE(a.steps.size() > 3);
  // Step 0 waits for the first VL_sf and K = 4 passes: 5 + 4 x 2 ms.
  CHECK(*a.steps[1].decision_ms == Approx(13.0));
  CHECK(*a.steps[1].hover_s == Approx(0.013));
  CHECK(a.steps[1].vlsf_age_steps == 0);
  for (std::size_t i = 2; i < a.steps.size(); ++i) {
    CHECK(*a.steps[i].decision_ms == 0.0);
    CHECK(a.steps[i].vlsf_age_steps == 1);
  }
}

TEST_CASE("virtual: a slow system slower than the flights makes VL_sf older, fresh waits for it",
          "[gl][dual]") {
  DualSystemConfig v = mode(DualMode::Virtual);
  v.slow_ms = 4000;  // longer than any move (a turn takes 667 ms, forward_9 3 s)
  v.fast_pass_ms = 1;
  const RunResult a = fly(v, 2);
  long long oldest = 0;
  for (std::size_t i = 2; i < a.steps.size(); ++i)
    oldest = std::max(oldest, *a.steps[i].vlsf_age_steps);
  CHECK(oldest >= 2);
  v.fresh = true;
  const RunResult f = fly(v, 2);
  for (std::size_t i = 1; i < f.steps.size(); ++i) {
    CHECK(f.steps[i].vlsf_age_steps == 0);
    CHECK(*f.steps[i].hover_s > 0);
  }
}

TEST_CASE("virtual with H = 2: one decision per chunk, the second action's VL_sf one step older",
          "[gl][dual]") {
  DualSystemConfig v = mode(DualMode::Virtual);
  const RunResult a = fly(v, 0, 2), b = fly(v, 0, 2);
  CHECK(recordsText(a) == recordsText(b));
  REQUIRE(a.steps.size() > 4);
  CHECK(a.steps[1].vlsf_age_steps == 0);
  CHECK(a.steps[2].vlsf_age_steps == 1);
  CHECK(a.steps[1].vlsf_version == a.steps[2].vlsf_version);
}

TEST_CASE("async flies an episode to its end on three threads", "[threads][dual]") {
  DualSystemConfig c = mode(DualMode::Async, true);
  c.events = true;
  c.time_scale = 0.01;
  const RunResult r = fly(c, 0, 1, 12);
  REQUIRE(r.steps.size() > 1);
  CHECK(r.steps.back().done);
  CHECK(r.decisions_in_records);
  long long last = 0;
  for (std::size_t i = 1; i < r.steps.size(); ++i) {
    REQUIRE(r.steps[i].decision_ms);
    REQUIRE(r.steps[i].vlsf_version);
    CHECK(*r.steps[i].vlsf_version >= last);  // never an older VL_sf than one used before
    last = *r.steps[i].vlsf_version;
    CHECK(*r.steps[i].hover_s == Approx(*r.steps[i].decision_ms / 1000));
  }
  // The log holds the three threads, in time order.
  std::map<std::string, int> threads;
  for (std::size_t i = 0; i < r.events.size(); ++i) {
    ++threads[r.events[i].thread];
    if (i > 0) CHECK(r.events[i].t_ms >= r.events[i - 1].t_ms);
  }
  CHECK(threads["env"] > 0);
  CHECK(threads["slow"] > 0);
  CHECK(threads["fast"] > 0);
}

TEST_CASE("async: a slow system ten times slower never stalls the fast loop", "[threads][dual]") {
  DualSystemConfig c = mode(DualMode::Async, true);
  c.time_scale = 0.002;  // a turn flies in 1.3 ms, forward_9 in 6 ms
  c.slow_delay_ms = 20;  // the slow system falls several waypoints behind
  c.events = true;
  const auto t0 = std::chrono::steady_clock::now();
  const RunResult r = fly(c, 1, 1, 16);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  REQUIRE(r.steps.size() > 4);
  long long oldest = 0;
  double worst = 0;
  for (std::size_t i = 2; i < r.steps.size(); ++i) {
    oldest = std::max(oldest, *r.steps[i].vlsf_age_steps);
    worst = std::max(worst, *r.steps[i].decision_ms);
  }
  // The UAV kept getting actions: no decision after the first waited for a slow update.
  CHECK(worst < 20);
  CHECK(oldest >= 2);  // the staleness shows in the records
  CHECK(secs < 30);
  // The fast system committed while the slow system was encoding (between its encode and its
  // publish events).
  bool overlapped = false;
  double encoding = -1;
  for (const RunEvent& e : r.events) {
    if (e.thread == "slow" && e.event == "encode") encoding = e.t_ms;
    if (e.thread == "slow" && e.event == "publish") encoding = -1;
    if (e.thread == "fast" && e.event == "commit" && encoding >= 0) overlapped = true;
  }
  CHECK(overlapped);
}

TEST_CASE("async fresh: every decision waits for the VL_sf of its own waypoint",
          "[threads][dual]") {
  DualSystemConfig c = mode(DualMode::Async, true);
  c.fresh = true;
  const RunResult r = fly(c, 2, 1, 12);
  REQUIRE(r.steps.size() > 1);
  for (std::size_t i = 1; i < r.steps.size(); ++i) CHECK(r.steps[i].vlsf_age_steps == 0);
}

TEST_CASE("async: a cancel mid-episode joins every thread and throws", "[threads][dual]") {
  std::atomic<bool> cancel{false};
  DualSystemConfig c = mode(DualMode::Async, true);
  c.cancel = &cancel;
  int seen = 0;
  CHECK_THROWS_WITH(fly(c, 0, 1, 40,
                        [&](const StepView&) {
                          if (++seen == 3) cancel = true;
                        }),
                    "interrupted");
  CHECK(seen == 3);
}

TEST_CASE(
    "async with blank frames flies lockstep's flight, to a stop or a collision alike, and "
    "joins its threads at either end",
    "[threads][dual]") {
  // Every VL_sf of a grey frame is the same, so staleness changes nothing: the async flight is
  // the lockstep one, whatever the thread timing.
  std::map<std::string, int> ends;
  for (int index = 0; index < 6; ++index) {
    const RunResult l = fly(mode(DualMode::Lockstep, true), index, 1, 30);
    const RunResult a = fly(mode(DualMode::Async, true), index, 1, 30);
    INFO(index);
    REQUIRE(a.steps.size() == l.steps.size());
    for (std::size_t i = 0; i < l.steps.size(); ++i) {
      CHECK(a.steps[i].action == l.steps[i].action);
      CHECK(a.steps[i].position.x == l.steps[i].position.x);
    }
    CHECK(a.reason == l.reason);
    const char* word = sim::toString(a.reason);
    ++ends[word ? word : "none"];
  }
  CHECK(ends["collision"] > 0);
  CHECK(ends["collision"] < 6);
}
