#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>

#include "agent/runtime/environment.h"
#include "agent/runtime/episode_runner.h"
#include "agent/runtime/policy.h"
#include "agent/runtime/run_recorder.h"
#include "core/error.h"
#include "sim/episode.h"
#include "support/support.h"
#include "worlds/world_json.h"

using namespace fsd;
using namespace fsd::agent;

using fsd::test::exampleWorld;
using fsd::test::sourcePath;

namespace {
// A made-up episode: a start and nothing else, as a script without a goal plays.
sim::ResolvedEpisode startingAt(const sim::FilePose& start) {
  sim::EpisodeOverrides o;
  o.start = start;
  return sim::resolveEpisode(std::nullopt, o);
}
}  // namespace

TEST_CASE("a script runs to its stop without ever starting the renderer", "[runner]") {
  Environment env(worlds::loadWorld(exampleWorld("demo")));
  ScriptPolicy script(
      {sim::Action::Ascend, sim::Action::Forward9, sim::Action::TurnLeft, sim::Action::Stop});
  int seen = 0;
  const RunResult r =
      runEpisode(env, script, startingAt({{0, -110, 2}, 90}), {}, [&](const StepView& v) {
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
  Environment env(worlds::loadWorld(exampleWorld("demo")));
  ScriptPolicy script({sim::Action::Forward3});
  const RunResult r = runEpisode(env, script, startingAt({{0, -110, 10}, 90}));
  CHECK(r.policy_silent);
  CHECK(r.reason == sim::EndReason::None);
  CHECK(r.steps.size() == 2);
}

TEST_CASE("depth is cast only when asked for, at the frame camera's size", "[runner]") {
  EnvironmentConfig cfg;
  cfg.camera.width = 32;
  cfg.camera.height = 24;
  Environment env(worlds::loadWorld(exampleWorld("demo")), cfg);
  ScriptPolicy script({sim::Action::Stop});
  RunNeeds needs;
  needs.depth = true;
  int depths = 0;
  runEpisode(env, script, startingAt({{0, -110, 10}, 90}), needs, [&](const StepView& v) {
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
  const sim::Episode ep = sim::loadEpisode(sourcePath("scenarios/figure4.jsonl"), 0);
  Environment env(worlds::loadWorld(ep.world_path));
  OraclePolicy oracle(ep.reference_actions);
  const RunResult r = runEpisode(env, oracle, sim::resolveEpisode(ep, {}));
  CHECK(r.reason == sim::EndReason::Stop);
  REQUIRE(r.steps.size() == ep.reference_actions.size() + 1);
  for (std::size_t i = 0; i < ep.reference_path.size(); ++i) {
    CHECK(r.steps[i].position.x == Approx(ep.reference_path[i].position.x).margin(1e-6));
    CHECK(r.steps[i].position.y == Approx(ep.reference_path[i].position.y).margin(1e-6));
    CHECK(r.steps[i].position.z == Approx(ep.reference_path[i].position.z).margin(1e-6));
  }
}

TEST_CASE("oracle playback without reference actions is a one-line error", "[runner]") {
  CHECK_THROWS_WITH(
      OraclePolicy({}, "bare"),
      "oracle playback needs an episode with reference_actions (episode \"bare\" has none)");
  PolicyOptions options;
  CHECK_THROWS_WITH(makePolicy("oracle", options),
                    "oracle playback needs an episode with reference_actions");
  options.reference_actions = std::vector<sim::Action>{sim::Action::Stop};
  CHECK(makePolicy("oracle", options)->name() == "oracle");
}

namespace {
// A policy that joins the registry from this file, as a learned policy joins from its own.
class HoverPolicy : public Policy {
 public:
  explicit HoverPolicy(int moves) : moves_(moves) {}
  std::string name() const override { return "test_hover"; }
  void reset(const PolicyContext& context) override {
    instruction = context.instruction;
    left_ = moves_;
  }
  std::optional<sim::Action> act(const Observation&) override {
    return left_-- > 0 ? sim::Action::Ascend : sim::Action::Stop;
  }
  std::string instruction;

 private:
  int moves_, left_ = 0;
};

const bool kHoverRegistered = registerPolicy("test_hover", [](const PolicyOptions& options) {
  return std::make_unique<HoverPolicy>(options.model_path.empty() ? 1 : 2);
});
}  // namespace

TEST_CASE("policies are made by name, and a registered one runs like the built-in ones",
          "[runner][policy]") {
  CHECK(kHoverRegistered);
  CHECK(policyNames() == std::vector<std::string>{"blind", "cma", "fsd", "oracle", "random",
                                                  "reactive", "script", "seq2seq", "test_hover"});
  PolicyOptions options;
  options.model_path = "two-moves.safetensors";
  auto policy = makePolicy("test_hover", options);
  REQUIRE(policy);
  CHECK(policy->name() == "test_hover");

  Environment env(worlds::loadWorld(exampleWorld("demo")));
  sim::EpisodeOverrides o;
  o.start = {{0, -110, 10}, 90};
  o.instruction = "climb twice";
  const RunResult r = runEpisode(env, *policy, sim::resolveEpisode(std::nullopt, o));
  CHECK(dynamic_cast<HoverPolicy&>(*policy).instruction == "climb twice");
  CHECK(r.reason == sim::EndReason::Stop);
  REQUIRE(r.steps.size() == 4);
  CHECK(r.steps[2].position.z == Approx(16));

  options.script = std::vector<sim::Action>{sim::Action::Stop};
  CHECK(makePolicy("script", options)->name() == "script");
}

TEST_CASE("an unknown policy, a script without actions, a second registration: one-line errors",
          "[runner][policy]") {
  CHECK_THROWS_WITH(makePolicy("lstm"),
                    "unknown policy 'lstm' (valid: blind, cma, fsd, oracle, random, reactive, "
                    "script, seq2seq, test_hover)");
  CHECK_THROWS_WITH(makePolicy("script"), "policy 'script' needs a `script` of actions");
  CHECK_THROWS_WITH(makePolicy("fsd"), "policy 'fsd' needs a `model` file");
  CHECK_THROWS_WITH(makePolicy("cma"), Catch::StartsWith("policy 'cma' needs a `model` file"));
  CHECK_THROWS_WITH(
      registerPolicy("oracle",
                     [](const PolicyOptions&) {
                       return std::make_unique<ScriptPolicy>(std::vector<sim::Action>{});
                     }),
      "policy 'oracle' is registered twice");
}

TEST_CASE("a run dump is refused over a folder of other files, with the one --force rule",
          "[runner][recorder]") {
  fsd::test::TempDir out("recorder");
  { std::ofstream(out / "keep.txt") << "mine"; }
  RecorderConfig config;
  CHECK_THROWS_WITH(RunRecorder(out.str(), config),
                    out.str() + ": already exists (use --force to replace it)");
  config.force = true;
  CHECK_THROWS_WITH(RunRecorder(out.str(), config),
                    out.str() +
                        ": expected a run dump (with trajectory.json) to replace, got a "
                        "folder that is not one");
  CHECK(std::filesystem::exists(out / "keep.txt"));
}

// An evaluation keeps one environment per world on each thread: frames taken in turns from two
// of them must be each one's own, as if it were alone on the thread.
TEST_CASE("two environments on one thread each render their own world", "[gl][runner]") {
  EnvironmentConfig cfg;
  cfg.camera.width = cfg.camera.height = 48;
  const worlds::Pose pose{{0, -110, 20}, worlds::degToRad(90)};
  auto alone = [&](const std::string& world) {
    Environment env(worlds::loadWorld(exampleWorld(world)), cfg);
    return env.frame(pose).clone();
  };
  const cv::Mat demo = alone("demo"), downtown = alone("downtown");
  REQUIRE(cv::norm(demo, downtown, cv::NORM_L1) > 0);
  Environment a(worlds::loadWorld(exampleWorld("demo")), cfg);
  Environment b(worlds::loadWorld(exampleWorld("downtown")), cfg);
  for (int round = 0; round < 2; ++round) {
    CHECK(cv::norm(a.frame(pose), demo, cv::NORM_L1) == 0);
    CHECK(cv::norm(b.frame(pose), downtown, cv::NORM_L1) == 0);
  }
}
