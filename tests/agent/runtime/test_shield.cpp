#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/core.hpp>

#include "agent/runtime/environment.h"
#include "agent/runtime/episode_runner.h"
#include "agent/runtime/faults.h"
#include "agent/runtime/shield.h"
#include "core/error.h"
#include "core/random.h"
#include "instructions/episode_builder.h"
#include "sim/simulator.h"
#include "support/support.h"
#include "worlds/world_json.h"

using namespace fsd;
using namespace fsd::agent;
using sim::Action;
using worlds::Vec3;

namespace {

// A 0.3 m wall across x = 10..10.3 (y -10..10, 30 m tall) and a 20 m block at x 40..60.
worlds::World wallWorld() {
  return worlds::parseWorld(
      R"({"schema": "fsdvln.world/1", "buildings": [)"
      R"({"id": "wall", "shape": "box", "center": [10.15, 0], "size": [0.3, 20], "height": 30},)"
      R"({"id": "block", "shape": "box", "center": [50, 0], "size": [20, 20], "height": 20}]})",
      "wall.json");
}

sim::StepRecord at(Vec3 p, double yaw_deg) {
  sim::StepRecord r;
  r.position = p;
  r.yaw_deg = yaw_deg;
  return r;
}

sim::ResolvedEpisode startingAt(const sim::FilePose& start, int max_steps = 100) {
  sim::EpisodeOverrides o;
  o.start = start;
  o.max_steps = max_steps;
  return sim::resolveEpisode(std::nullopt, o);
}

std::vector<Action> randomScript(Rng& rng, int n) {
  std::vector<Action> a;
  for (int i = 0; i < n; ++i) a.push_back(static_cast<Action>(rng.integer(1, 7)));
  return a;
}

}  // namespace

TEST_CASE("the shield replaces a hazardous move by the first safe one in its order", "[shield]") {
  sim::Simulator sim(wallWorld());
  const ShieldConfig config;
  // Facing the wall from x = 4: forward_9 and forward_6 hit it, forward_3 ends 3 m from it.
  ShieldDecision d = shieldMove(sim, config, at({4, 0, 5}, 0), Action::Forward9);
  CHECK(d.action == Action::Forward3);
  REQUIRE(d.intervention);
  CHECK(d.intervention->proposed == Action::Forward9);
  CHECK(d.intervention->reason == "collision");
  // From x = 6 forward_3 ends 1 m from the wall; the climb (to 8 m) keeps 4 m.
  d = shieldMove(sim, config, at({6, 0, 5}, 0), Action::Forward3);
  CHECK(d.action == Action::Ascend);
  CHECK(d.intervention->reason == "clearance");
  CHECK(d.intervention->min_clearance_m == Approx(1).margin(1e-3));
  // A refused descent (altitude) far from anything still says how far: the exact least
  // clearance along it, not an infinity.
  {
    const ShieldDecision low = shieldMove(sim, config, at({-20, -20, 4}, 0), Action::Descend);
    CHECK(low.intervention->min_clearance_m == Approx(sim.clearance({-20, -20, 1})).margin(1e-3));
  }
  // 1.5 m from the wall, a climb past its top comes no closer than the UAV already is: allowed.
  d = shieldMove(sim, config, at({8.5, 9, 28.5}, 0), Action::Forward3);
  CHECK(d.action == Action::Ascend);
  // A descent to below 2 m beside the wall, heading north: the right turn would face the wall
  // (blocked 6 m ahead), so the shield turns left; heading south, right.
  d = shieldMove(sim, config, at({8, 0, 4}, 90), Action::Descend);
  CHECK(d.intervention->reason == "altitude");
  CHECK(d.action == Action::TurnLeft);
  d = shieldMove(sim, config, at({8, 0, 4}, -90), Action::Descend);
  CHECK(d.action == Action::TurnRight);
  // Safe moves, stops and turns are never touched.
  for (Action a : {Action::Stop, Action::TurnLeft, Action::TurnRight}) {
    d = shieldMove(sim, config, at({9, 0, 5}, 0), a);
    CHECK(d.action == a);
    CHECK_FALSE(d.intervention);
  }
  d = shieldMove(sim, config, at({4, 0, 5}, 180), Action::Forward9);
  CHECK(d.action == Action::Forward9);
  CHECK_FALSE(d.intervention);
  // A descent to below 2 m.
  d = shieldMove(sim, config, at({-20, -20, 4}, 0), Action::Descend);
  CHECK(d.intervention->reason == "altitude");
  CHECK((d.action == Action::TurnLeft || d.action == Action::TurnRight));
}

TEST_CASE("the shield never replaces a move that keeps the margin", "[shield]") {
  sim::Simulator sim(worlds::loadWorld(test::exampleWorld("downtown")));
  const ShieldConfig config;
  Rng rng(11);
  long long safe = 0, hazardous = 0;
  for (int k = 0; k < 3000; ++k) {
    const Vec3 p{rng.uniform(-250, 250), rng.uniform(-250, 250), rng.uniform(1, 60)};
    if (sim.collisionWorld().overlap(p)) continue;
    const sim::StepRecord r = at(p, rng.uniform(-179, 180));
    const Action a = static_cast<Action>(rng.integer(1, 7));
    const sim::PlannedMove plan = sim::planMove(sim.config(), p, r.yaw_deg, a);
    const bool ok = sim::assessMove(sim, p, plan.position).hazard == sim::Hazard::None;
    const ShieldDecision d = shieldMove(sim, config, r, a);
    if (ok) {
      ++safe;
      CHECK(d.action == a);
      CHECK_FALSE(d.intervention);
    } else {
      ++hazardous;
      CHECK(d.action != a);
      REQUIRE(d.intervention);
      // What it flies instead is safe.
      const sim::PlannedMove instead = sim::planMove(sim.config(), p, r.yaw_deg, d.action);
      CHECK(sim::assessMove(sim, p, instead.position).hazard == sim::Hazard::None);
    }
  }
  CHECK(safe > 1000);
  CHECK(hazardous > 50);
}

TEST_CASE("oracle playback of data set references meets no intervention", "[shield]") {
  Environment env(worlds::loadWorld(test::exampleWorld("village")));
  instructions::EpisodeBuilder builder(env.sim());
  int flown = 0;
  for (std::uint64_t seed = 0; flown < 25 && seed < 200; ++seed) {
    auto e = builder.build(seed);
    if (!e) continue;
    e->episode_id = "e" + std::to_string(seed);
    ++flown;
    const sim::ResolvedEpisode run = sim::resolveEpisode(*e, {});
    ShieldedPolicy shielded(std::make_unique<OraclePolicy>(e->reference_actions), env.sim());
    const RunResult r = runEpisode(env, shielded, run);
    CHECK(shielded.interventions() == 0);
    CHECK(r.reason == sim::EndReason::Stop);
    for (const sim::StepRecord& s : r.steps) CHECK_FALSE(s.intervention);
  }
  CHECK(flown == 25);
}

TEST_CASE("a shielded run records each intervention and never collides", "[shield]") {
  Environment env(wallWorld());
  // Straight at the wall: forward_9 from x = 4 becomes forward_3 (recorded), then the next
  // forward_9s are refused until the script turns away.
  ShieldedPolicy shielded(std::make_unique<ScriptPolicy>(std::vector<Action>{
                              Action::Forward9, Action::Forward9, Action::Stop}),
                          env.sim());
  const RunResult r = runEpisode(env, shielded, startingAt({{4, 0, 5}, 0}));
  REQUIRE(r.steps.size() == 4);
  CHECK(*r.steps[1].action == Action::Forward3);
  REQUIRE(r.steps[1].intervention);
  CHECK(r.steps[1].intervention->proposed == Action::Forward9);
  CHECK(sim::stepRecordJson(r.steps[1]).find(R"("intervention":{"proposed":"forward_9")") !=
        std::string::npos);
  CHECK(r.steps[2].intervention);
  CHECK_FALSE(r.steps[3].intervention);  // the stop
  CHECK(r.reason == sim::EndReason::Stop);
  CHECK(shielded.interventions() == 2);

  // Random scripts from random starts in a city: collisions without the shield, none with it.
  Environment city(worlds::loadWorld(test::exampleWorld("downtown")));
  Rng rng(5);
  int collidedOff = 0, collidedOn = 0, runs = 0;
  while (runs < 150) {
    const Vec3 p{rng.uniform(-200, 200), rng.uniform(-200, 200), rng.uniform(1, 30)};
    if (city.sim().collisionWorld().overlap(p)) continue;
    ++runs;
    const std::vector<Action> script = randomScript(rng, 40);
    const sim::ResolvedEpisode run = startingAt({p, rng.uniform(-179, 180)});
    ScriptPolicy plain(script);
    collidedOff += runEpisode(city, plain, run).reason == sim::EndReason::Collision;
    ShieldedPolicy guarded(std::make_unique<ScriptPolicy>(script), city.sim());
    collidedOn += runEpisode(city, guarded, run).reason == sim::EndReason::Collision;
  }
  CHECK(collidedOff > 20);
  CHECK(collidedOn == 0);
}

TEST_CASE("with noise and wind the widened shield keeps random flights clear", "[shield][faults]") {
  Environment city(worlds::loadWorld(test::exampleWorld("downtown")));
  const FaultSpec faults = parseFaultSpec("noise:pos=0.3,yaw=3;wind:speed=0.5,dir=30,gust=0.3");
  ShieldConfig widened;
  widened.faults = faults;
  Rng rng(9);
  int off = 0, narrow = 0, wide = 0, runs = 0;
  while (runs < 150) {
    const Vec3 p{rng.uniform(-200, 200), rng.uniform(-200, 200), rng.uniform(1, 30)};
    if (city.sim().clearance(p) < 1.5 || p.z < 1) continue;
    const std::uint64_t seed = static_cast<std::uint64_t>(runs++);
    const std::vector<Action> script = randomScript(rng, 40);
    const sim::ResolvedEpisode run = startingAt({p, rng.uniform(-179, 180)});
    FaultInjector i1(faults, city.sim().config(), seed), i2(faults, city.sim().config(), seed),
        i3(faults, city.sim().config(), seed);
    ScriptPolicy plain(script);
    off += runEpisode(city, plain, run, {}, {}, &i1).reason == sim::EndReason::Collision;
    ShieldedPolicy n(std::make_unique<ScriptPolicy>(script), city.sim());
    narrow += runEpisode(city, n, run, {}, {}, &i2).reason == sim::EndReason::Collision;
    ShieldedPolicy w(std::make_unique<ScriptPolicy>(script), city.sim(), widened);
    const RunResult r = runEpisode(city, w, run, {}, {}, &i3);
    wide += r.reason == sim::EndReason::Collision;
    for (std::size_t k = 1; k < r.steps.size(); ++k)
      if (r.steps[k].action != Action::Stop) CHECK(r.steps[k].faults);
  }
  CHECK(off > 20);
  CHECK(narrow < off);
  CHECK(wide == 0);
}

TEST_CASE("under noise a UAV on the ground still takes off", "[shield][faults]") {
  sim::Simulator sim(wallWorld());
  ShieldConfig noisy;
  noisy.faults = parseFaultSpec("noise:pos=0.5");
  // On the ground (centre 1 m up): the noise is none at the start of the climb, all at its end.
  ShieldDecision d = shieldMove(sim, noisy, at({-30, -30, 1}, 0), Action::Ascend);
  CHECK(d.action == Action::Ascend);
  CHECK_FALSE(d.intervention);
  // Level flight 1 m up could be pushed into the ground by 0.5 m of noise: refused, a climb
  // instead.
  d = shieldMove(sim, noisy, at({-30, -30, 1}, 0), Action::Forward3);
  REQUIRE(d.intervention);
  CHECK(d.intervention->reason == "drift");
  CHECK(d.action == Action::Ascend);
}

TEST_CASE("fault specs parse, print canonically and refuse bad items", "[faults]") {
  const FaultSpec s = parseFaultSpec(
      " noise:pos=0.2,yaw=2 ; wind:speed=0.3,dir=90,gust=0.1;drop:p=0.25;stall:p=0.1,steps=4;"
      "depth:sigma=0.05,dropout=0.02");
  CHECK(s.noise_pos_m == 0.2);
  CHECK(s.noise_yaw_deg == 2);
  CHECK(s.wind_speed == 0.3);
  CHECK(s.wind_dir_deg == 90);
  CHECK(s.wind_gust == 0.1);
  CHECK(s.drop_p == 0.25);
  CHECK(s.stall_steps == 4);
  CHECK(s.depth_dropout == 0.02);
  CHECK(s.moves());
  CHECK(s.frames());
  CHECK(s.depth());
  CHECK(s.bound(2, true) == Approx(0.2 + 0.4 * 2));
  CHECK(s.bound(2, false) == Approx(0.8));
  const std::string text = faultSpecText(s);
  CHECK(text ==
        "noise:pos=0.2,yaw=2;wind:speed=0.3,dir=90,gust=0.1;drop:p=0.25;stall:p=0.1,steps=4;"
        "depth:sigma=0.05,dropout=0.02");
  CHECK(faultSpecText(parseFaultSpec(text)) == text);
  CHECK(faultSpecText(parseFaultSpec("")) == "none");
  CHECK_FALSE(parseFaultSpec("none").any());

  auto message = [](const std::string& spec) {
    try {
      parseFaultSpec(spec);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(message("wind:sped=1") ==
        "--faults: 'wind:sped=1': unknown key 'sped' (valid: dir, gust, speed)");
  CHECK(message("rain:p=1") ==
        "--faults: 'rain:p=1': unknown fault 'rain' (valid: depth, drop, noise, stall, wind)");
  CHECK(message("drop:p=2") == "--faults: 'drop:p=2': p: expected 0 to 1, got 2");
  CHECK(message("drop:p=nan") == "--faults: 'drop:p=nan': p: expected a number, got 'nan'");
  CHECK(message("noise") == "--faults: 'noise': expected noise:KEY=VALUE[,KEY=VALUE], got no keys");
  CHECK(message("drop:p=0.1;drop:p=0.2") == "--faults: 'drop:p=0.2': fault 'drop' given twice");
  CHECK(message("stall:p=0.1,steps=2.5") ==
        "--faults: 'stall:p=0.1,steps=2.5': steps: expected a whole number of at least 1, got "
        "2.5");
  CHECK(message("noise:pos=1,pos=2") == "--faults: 'noise:pos=1,pos=2': pos given twice");
  // The canonical text keeps every digit.
  CHECK(faultSpecText(parseFaultSpec("drop:p=1e-7")) == "drop:p=0.0000001");
  CHECK(parseFaultSpec(faultSpecText(parseFaultSpec("drop:p=0.123456789"))).drop_p == 0.123456789);
}

TEST_CASE("the fault injector is seeded and stays within its bound", "[faults]") {
  const FaultSpec spec = parseFaultSpec("noise:pos=0.3,yaw=4;wind:speed=0.5,dir=0,gust=0.2");
  const sim::SimulatorConfig sc;
  FaultInjector a(spec, sc, 7), b(spec, sc, 7), c(spec, sc, 8);
  const sim::StepRecord r = at({0, 0, 10}, 0);
  bool differs = false;
  double meanDx = 0;
  for (int k = 0; k < 2000; ++k) {
    const Action act = static_cast<Action>(k % 8);
    const sim::MoveDisturbance x = a.disturb(r, act), y = b.disturb(r, act), z = c.disturb(r, act);
    CHECK(x.offset_m.x == y.offset_m.x);
    CHECK(x.yaw_deg == y.yaw_deg);
    differs = differs || x.offset_m.x != z.offset_m.x;
    const double duration = sim::planMove(sc, r.position, r.yaw_deg, act).duration_s;
    const double len = std::sqrt(x.offset_m.x * x.offset_m.x + x.offset_m.y * x.offset_m.y +
                                 x.offset_m.z * x.offset_m.z);
    const bool translation =
        act != Action::Stop && act != Action::TurnLeft && act != Action::TurnRight;
    CHECK(len <= spec.bound(duration, translation) + 1e-12);
    CHECK(std::abs(x.yaw_deg) <= (act == Action::Stop ? 0 : 4));
    if (act == Action::Stop) CHECK(len == 0);
    if (act == Action::Forward9) meanDx += x.offset_m.x / duration;
  }
  CHECK(differs);
  CHECK(meanDx / 250 == Approx(0.5).margin(0.05));  // the constant wind, east
  // Every action draws as many values: after equally many actions of any kind, two injectors of
  // one seed give the same disturbance again (two runs of an episode stay paired).
  FaultInjector p(spec, sc, 21), q(spec, sc, 21);
  for (int k = 0; k < 30; ++k) {
    p.disturb(r, static_cast<Action>(k % 8));
    q.disturb(r, static_cast<Action>((k * 5 + 3) % 8));
  }
  const sim::MoveDisturbance pd = p.disturb(r, Action::Forward9),
                             qd = q.disturb(r, Action::Forward9);
  CHECK(pd.offset_m.x == qd.offset_m.x);
  CHECK(pd.offset_m.y == qd.offset_m.y);
  CHECK(pd.yaw_deg == qd.yaw_deg);
  a.reset();
  FaultInjector fresh(spec, sc, 7);
  CHECK(a.disturb(r, Action::Forward3).offset_m.y == fresh.disturb(r, Action::Forward3).offset_m.y);
}

namespace {
// Remembers the first pixel of every frame it is given.
class FrameProbe : public Policy {
 public:
  std::vector<int> seen;
  std::string name() const override { return "probe"; }
  bool needsFrames() const override { return true; }
  void reset(const PolicyContext&) override { seen.clear(); }
  std::optional<Action> act(const Observation& o) override {
    seen.push_back(o.rgb ? o.rgb->at<cv::Vec3b>(0, 0)[0] : -1);
    return Action::TurnLeft;
  }
};

cv::Mat frameOf(int level) {
  return cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(level));
}
}  // namespace

TEST_CASE("dropped and stalled frames hand the policy its last frame", "[faults]") {
  auto run = [](const std::string& spec, std::vector<int>* ages) {
    auto probe = std::make_unique<FrameProbe>();
    FrameProbe* p = probe.get();
    FaultyInputsPolicy faulty(std::move(probe), parseFaultSpec(spec), 3);
    faulty.reset({});
    for (int step = 0; step < 12; ++step) {
      sim::StepRecord r;
      r.step = step;
      const cv::Mat f = frameOf(step);
      Observation o;
      o.record = &r;
      o.rgb = &f;
      faulty.act(o);
      sim::StepRecord next;
      faulty.annotate(next);
      if (ages) ages->push_back(next.faults->frame_age_steps);
    }
    return p->seen;
  };
  std::vector<int> ages;
  // Every frame dropped: the first one, always.
  CHECK(run("drop:p=1", &ages) == std::vector<int>(12, 0));
  CHECK(ages == std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11});
  // No faults: each frame its own.
  const std::vector<int> own = run("none", nullptr);
  for (int i = 0; i < 12; ++i) CHECK(own[std::size_t(i)] == i);
  // A stall (certain at each chance) holds a frame for 3 steps, then takes a new one.
  ages.clear();
  const std::vector<int> stalled = run("stall:p=1,steps=3", &ages);
  CHECK(stalled == std::vector<int>{0, 0, 0, 0, 4, 4, 4, 4, 8, 8, 8, 8});
  CHECK(ages == std::vector<int>{0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3});
  // Half the frames dropped: the same ones for the same seed.
  CHECK(run("drop:p=0.5", nullptr) == run("drop:p=0.5", nullptr));
}
