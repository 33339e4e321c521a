#include <catch2/catch.hpp>

#include "agent/runtime/environment.h"
#include "agent/runtime/episode_runner.h"
#include "agent/runtime/policy.h"
#include "sim/episode.h"
#include "core/error.h"
#include "worlds/world_json.h"

using namespace fsd;
using namespace fsd::agent;

namespace {
std::string source(const std::string& rel) { return std::string(FSDVLN_SOURCE_DIR) + "/" + rel; }
}  // namespace

TEST_CASE("a script runs to its stop without ever starting the renderer", "[runner]") {
  Environment env(worlds::loadWorld(source("worlds/examples/demo.json")));
  ScriptPolicy script({sim::Action::Ascend, sim::Action::Forward9, sim::Action::TurnLeft,
                       sim::Action::Stop});
  EpisodeSpec spec;
  spec.start = {{0, -110, 2}, 90};
  int seen = 0;
  const RunResult r = runEpisode(env, script, spec, {}, [&](const StepView& v) {
    CHECK(v.record.step == seen++);
    CHECK(v.frame == nullptr);
    CHECK(v.depth == nullptr);
  });
  CHECK(seen == 5);
  REQUIRE(r.steps.size() == 5);
  CHECK(r.reason == sim::EndReason::Stop);
  CHECK_FALSE(r.policy_silent);
  CHECK(r.steps[2].position.y == Approx(-101));
  CHECK(r.steps[3].yaw_deg == Approx(120));
  CHECK_FALSE(env.rendererStarted());
}

TEST_CASE("a script that runs out before stop leaves the episode open", "[runner]") {
  Environment env(worlds::loadWorld(source("worlds/examples/demo.json")));
  ScriptPolicy script({sim::Action::Forward3});
  EpisodeSpec spec;
  spec.start = {{0, -110, 10}, 90};
  const RunResult r = runEpisode(env, script, spec);
  CHECK(r.policy_silent);
  CHECK(r.reason == sim::EndReason::None);
  CHECK(r.steps.size() == 2);
}

TEST_CASE("depth is cast only when asked for, at the frame camera's size", "[runner]") {
  EnvironmentConfig cfg;
  cfg.camera.width = 32;
  cfg.camera.height = 24;
  Environment env(worlds::loadWorld(source("worlds/examples/demo.json")), cfg);
  ScriptPolicy script({sim::Action::Stop});
  EpisodeSpec spec;
  spec.start = {{0, -110, 10}, 90};
  RunNeeds needs;
  needs.depth = true;
  int depths = 0;
  runEpisode(env, script, spec, needs, [&](const StepView& v) {
    REQUIRE(v.depth);
    CHECK(v.depth->width == 32);
    CHECK(v.depth->height == 24);
    ++depths;
  });
  CHECK(depths == 2);
  CHECK_FALSE(env.rendererStarted());
}

TEST_CASE("oracle playback of the Figure 4 episode follows its reference and succeeds",
          "[runner]") {
  const sim::Episode ep = sim::loadEpisode(source("scenarios/figure4.jsonl"), 0);
  Environment env(worlds::loadWorld(ep.world_path));
  OraclePolicy oracle;
  EpisodeSpec spec;
  spec.start = ep.start;
  spec.goal = ep.goal;
  spec.max_steps = ep.max_steps;
  spec.episode = &ep;
  const RunResult r = runEpisode(env, oracle, spec);
  CHECK(r.reason == sim::EndReason::Stop);
  REQUIRE(r.steps.size() == ep.reference_actions.size() + 1);
  for (std::size_t i = 0; i < ep.reference_path.size(); ++i) {
    CHECK(r.steps[i].position.x == Approx(ep.reference_path[i].position.x).margin(1e-6));
    CHECK(r.steps[i].position.y == Approx(ep.reference_path[i].position.y).margin(1e-6));
    CHECK(r.steps[i].position.z == Approx(ep.reference_path[i].position.z).margin(1e-6));
  }
}

TEST_CASE("oracle playback without reference actions is a one-line error", "[runner]") {
  Environment env(worlds::loadWorld(source("worlds/examples/demo.json")));
  sim::Episode ep;
  ep.episode_id = "bare";
  OraclePolicy oracle;
  EpisodeSpec spec;
  spec.start = {{0, -110, 10}, 90};
  spec.episode = &ep;
  try {
    runEpisode(env, oracle, spec);
    FAIL("accepted an episode without reference actions");
  } catch (const Error& e) {
    CHECK(std::string(e.what()) ==
          "oracle playback needs an episode with reference_actions (episode \"bare\" has none)");
  }
}
