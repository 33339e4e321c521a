// FsdPolicy in the runtime: registered as fsd, its frames at the model's size, its step-record
// fields, determinism, the chunk of H > 1, and what it may not see (the privileged-information
// test: by type, and by flying with the goal and the reference changed).
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <type_traits>

#include "agent/model/fsd_model.h"
#include "agent/runtime/environment.h"
#include "agent/runtime/episode_runner.h"
#include "agent/runtime/fsd_policy.h"
#include "agent/runtime/play.h"
#include "agent/runtime/scenario.h"
#include "core/error.h"
#include "core/files.h"
#include "core/random.h"
#include "instructions/dataset.h"
#include "sim/episode.h"
#include "support/support.h"
#include "worlds/world_json.h"

using namespace fsd;
using namespace fsd::agent;
namespace fs = std::filesystem;
using fsd::test::exampleWorld;
using fsd::test::TempDir;

// ------------------------------------------------------------ what a learned policy is given

namespace {
// Detects a member by name, so that the test fails to hold the day someone adds a goal or a
// reference to what the runner hands a policy.
#define FSD_HAS_MEMBER(trait, member) \
  template <class T, class = void>    \
  struct trait : std::false_type {};  \
  template <class T>                  \
  struct trait<T, std::void_t<decltype(std::declval<T&>().member)>> : std::true_type {};
FSD_HAS_MEMBER(HasGoal, goal)
FSD_HAS_MEMBER(HasReferencePath, reference_path)
FSD_HAS_MEMBER(HasReferenceActions, reference_actions)
FSD_HAS_MEMBER(HasClauses, clauses)
FSD_HAS_MEMBER(HasLandmarks, landmarks)
FSD_HAS_MEMBER(HasEpisode, episode)
#undef FSD_HAS_MEMBER

template <class T>
constexpr bool knowsNoAnswer() {
  return !HasGoal<T>::value && !HasReferencePath<T>::value && !HasReferenceActions<T>::value &&
         !HasClauses<T>::value && !HasLandmarks<T>::value && !HasEpisode<T>::value;
}

// The one way into a policy for an episode is reset(PolicyContext); the context, the
// observation and the step record in it carry no goal and no reference, and an episode does not
// turn into a context by itself.
static_assert(std::is_same_v<decltype(&Policy::reset), void (Policy::*)(const PolicyContext&)>);
static_assert(knowsNoAnswer<PolicyContext>());
static_assert(knowsNoAnswer<Observation>());
static_assert(knowsNoAnswer<sim::StepRecord>());
static_assert(!std::is_convertible_v<const sim::Episode&, PolicyContext>);
static_assert(!std::is_convertible_v<const sim::ResolvedEpisode&, PolicyContext>);
// FsdPolicy is made from a model and a seed, nothing about the episode.
static_assert(
    std::is_constructible_v<FsdPolicy, std::shared_ptr<const model::FsdModel>, std::uint64_t>);
static_assert(!std::is_constructible_v<FsdPolicy, std::shared_ptr<const model::FsdModel>,
                                       std::uint64_t, const sim::Episode&>);

// ------------------------------------------------------------ fixtures

// A data set of the demo world, built once (0.3 s): its vocabulary and episodes.
const std::string& dataset() {
  static const TempDir folder("fsd-policy-ds", false);
  static const std::string dir = [] {
    instructions::DatasetConfig c;
    c.worlds = {exampleWorld("demo")};
    c.episodes = 20;
    c.seed = 3;
    c.out = folder.str();
    instructions::buildDataset(c);
    return folder.str();
  }();
  return dir;
}

// An untrained model for the data set with every weight shaken: as initialised (adaLN-Zero,
// a zero output layer) it flies forward_3 whatever it sees, which would make the
// privileged-information test hold for nothing.
std::shared_ptr<const model::FsdModel> sensitiveModel(model::Config config = {},
                                                      double shake = 0.1) {
  auto m = std::make_shared<model::FsdModel>(model::FsdModel::initialized(
      config, instructions::Tokenizer::load(dataset() + "/vocab.json"), 4));
  Rng rng(5);
  for (const auto& np : m->net.params()) {
    auto& v = np.param->value;
    for (Eigen::Index i = 0; i < v.size(); ++i) v.data()[i] += float(shake * rng.normalPaired());
  }
  return m;
}

sim::Episode trainEpisode(int index) {
  return sim::loadEpisode(dataset() + "/train.jsonl", index);
}

struct Flight {
  std::vector<sim::StepRecord> steps;
  std::vector<sim::Action> actions() const {
    std::vector<sim::Action> a;
    for (const auto& r : steps)
      if (r.action) a.push_back(*r.action);
    return a;
  }
};

Flight fly(std::shared_ptr<const model::FsdModel> m, const sim::Episode& ep, int maxSteps,
           std::uint64_t seed = 0, const RunNeeds& needs = {},
           const std::function<void(const StepView&)>& onStep = {}) {
  Environment env(worlds::loadWorld(ep.world_path));
  FsdPolicy policy(std::move(m), seed);
  sim::EpisodeOverrides o;
  o.max_steps = maxSteps;
  return {runEpisode(env, policy, sim::resolveEpisode(ep, o), needs, onStep).steps};
}

}  // namespace

// ------------------------------------------------------------ tests

TEST_CASE("fsd is registered, and its factory refuses a missing, bad or foreign model",
          "[policy][fsd]") {
  const auto names = policyNames();
  CHECK(std::find(names.begin(), names.end(), "fsd") != names.end());
  TempDir dir("fsd-factory");
  PolicyOptions o;
  CHECK_THROWS_WITH(makePolicy("fsd", o), "policy 'fsd' needs a `model` file");
  o.model_path = dir / "missing.safetensors";
  CHECK_THROWS_AS(makePolicy("fsd", o), Error);
  { std::ofstream(dir / "junk.safetensors") << "not a model"; }
  o.model_path = dir / "junk.safetensors";
  CHECK_THROWS_WITH(makePolicy("fsd", o), Catch::StartsWith(o.model_path + ": "));

  o.model_path = dir / "m.safetensors";
  model::FsdModel::initialized(model::Config{},
                               instructions::Tokenizer::build({"fly up and stop at the tower"}), 1)
      .save(o.model_path);
  CHECK(makePolicy("fsd", o)->name() == "fsd");
  o.dataset_vocab_path = dataset() + "/vocab.json";
  CHECK_THROWS_WITH(makePolicy("fsd", o),
                    Catch::StartsWith(o.model_path + ": vocabulary differs from " +
                                      o.dataset_vocab_path + "'s: "));
}

TEST_CASE("fsd sees 96x96 frames while the run's frames keep the scenario camera's size",
          "[gl][policy][fsd]") {
  const auto m = sensitiveModel();
  FsdPolicy probe(m);
  REQUIRE(probe.camera());
  CHECK(probe.camera()->width == 96);
  CHECK(probe.camera()->height == 96);
  RunNeeds needs;
  needs.frames = true;
  int seen = 0;
  // encodeFrame refuses a frame of another size, so flying at all shows the policy's size.
  const Flight f = fly(m, trainEpisode(0), 4, 0, needs, [&](const StepView& v) {
    REQUIRE(v.frame);
    CHECK(v.frame->cols == 224);
    CHECK(v.frame->rows == 224);
    ++seen;
  });
  CHECK(seen == int(f.steps.size()));
}

TEST_CASE("fsd fills decision_ms and vlsf_version, and the same seed flies the same steps",
          "[gl][policy][fsd]") {
  const auto m = sensitiveModel();
  const sim::Episode ep = trainEpisode(1);
  const Flight a = fly(m, ep, 12, 7), b = fly(m, ep, 12, 7);
  REQUIRE(a.steps.size() > 1);
  CHECK_FALSE(a.steps[0].decision_ms);
  CHECK_FALSE(a.steps[0].vlsf_version);
  for (std::size_t i = 1; i < a.steps.size(); ++i) {
    REQUIRE(a.steps[i].decision_ms);
    CHECK(*a.steps[i].decision_ms > 0);
    // H = 1: one slow update per waypoint, so action i was decided with version i.
    CHECK(a.steps[i].vlsf_version == static_cast<long long>(i));
  }
  REQUIRE(a.steps.size() == b.steps.size());
  for (std::size_t i = 0; i < a.steps.size(); ++i) {
    CHECK(a.steps[i].position.x == b.steps[i].position.x);
    CHECK(a.steps[i].position.y == b.steps[i].position.y);
    CHECK(a.steps[i].position.z == b.steps[i].position.z);
    CHECK(a.steps[i].vlsf_version == b.steps[i].vlsf_version);
  }
  CHECK(a.actions() == b.actions());
}

TEST_CASE("with H = 2 the chunk's second action runs before the next call", "[gl][policy][fsd]") {
  model::Config c;
  c.fast.horizon = 2;
  // Unshaken: the untrained model never stops, so the flight holds several chunks.
  const Flight f = fly(sensitiveModel(c, 0), trainEpisode(2), 9);
  REQUIRE(f.steps.size() >= 4);
  for (std::size_t i = 1; i < f.steps.size(); ++i) {
    // Steps 1 and 2 come from the chunk of version 1, steps 3 and 4 from version 2, ...
    CHECK(f.steps[i].vlsf_version == static_cast<long long>((i + 1) / 2));
  }
}

TEST_CASE("fsd flies the same with another goal and reference, not with another instruction",
          "[gl][policy][fsd][privileged]") {
  const auto m = sensitiveModel();
  const sim::Episode ep = trainEpisode(3);
  REQUIRE_FALSE(ep.reference_actions.empty());
  sim::Episode altered = ep;
  altered.goal.position = {ep.goal.position.x + 80, ep.goal.position.y - 60, 5};
  altered.goal.radius_m = 3;
  altered.reference_path = {altered.start};
  altered.reference_actions = {sim::Action::TurnLeft, sim::Action::Ascend, sim::Action::Stop};
  altered.clauses.clear();
  altered.landmarks = {"nowhere"};
  const Flight base = fly(m, ep, 15), other = fly(m, altered, 15);
  REQUIRE(base.steps.size() == other.steps.size());
  CHECK(base.actions() == other.actions());
  for (std::size_t i = 0; i < base.steps.size(); ++i) {
    CHECK(base.steps[i].position.x == other.steps[i].position.x);
    CHECK(base.steps[i].position.y == other.steps[i].position.y);
    CHECK(base.steps[i].position.z == other.steps[i].position.z);
  }
  // What the policy may see does change its flight, so the equality above means something.
  sim::Episode reworded = ep;
  reworded.instruction = "Turn around, climb high and fly to the far corner of the city.";
  CHECK(fly(m, reworded, 15).actions() != base.actions());
}

TEST_CASE("an untrained model from init flies a data set episode through play, twice the same",
          "[gl][play][fsd]") {
  TempDir dir("fsd-play");
  model::FsdModel::initialized(model::Config{},
                               instructions::Tokenizer::load(dataset() + "/vocab.json"), 0)
      .save(dir / "m.safetensors");
  {
    std::ofstream(dir / "s.json") << R"({"schema": "fsdvln.scenario/1", "policy": "fsd",
        "model": "m.safetensors", "max_steps": 12,
        "episode": {"file": ")" << dataset() + "/train.jsonl"
                                  << R"(", "index": 0}})";
  }
  const Scenario s = loadScenario(dir / "s.json");
  PlayOptions o;
  o.out_dir = dir / "a";
  const PlayReport ra = playScenario(s, o);
  o.out_dir = dir / "b";
  playScenario(s, o);
  auto fa = fsd::test::folderFiles(dir.path() / "a"), fb = fsd::test::folderFiles(dir.path() / "b");
  // Measured decision times are the one difference, and they live apart from the trajectory.
  REQUIRE(fa.count("timing.jsonl") == 1);
  REQUIRE(fb.count("timing.jsonl") == 1);
  CHECK(std::count(fa["timing.jsonl"].begin(), fa["timing.jsonl"].end(), '\n') == ra.steps);
  CHECK(fa["timing.jsonl"].rfind("{\"step\":1,\"decision_ms\":", 0) == 0);
  fa.erase("timing.jsonl");
  fb.erase("timing.jsonl");
  CHECK(fa == fb);
  CHECK(ra.steps >= 1);
  CHECK(fa.count("metrics.json") == 1);
  CHECK(fa.count("frames/0000.png") == 1);
  const std::string& traj = fa["trajectory.json"];
  CHECK(traj.find("\"decision_ms\":null,\"vlsf_version\":1}") != std::string::npos);
  CHECK(traj.find("\"decision_ms\":1") == std::string::npos);
  CHECK(traj.find("\"episode_id\": \"train_000000\"") != std::string::npos);

  // A model for another vocabulary is refused before anything is written.
  model::FsdModel::initialized(model::Config{}, instructions::Tokenizer::build({"other words"}), 0)
      .save(dir / "m.safetensors");
  o.out_dir = dir / "c";
  CHECK_THROWS_WITH(playScenario(loadScenario(dir / "s.json"), o),
                    Catch::Contains("m.safetensors: vocabulary differs from "));
  CHECK_FALSE(fs::exists(dir / "c"));
}
