// The baselines' trainer: they learn what fsd learns on the fork episodes, the same bytes with
// any thread count and after a resume, and the random policy's one statistic.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>

#include "agent/train/baseline_trainer.h"
#include "agent/train/frames.h"
#include "core/error.h"
#include "fork_data.h"
#include "support/support.h"
#include "worlds/world_json.h"

namespace train = fsd::agent::train;
namespace bl = fsd::agent::baselines;
using fsd::sim::Action;

namespace {

train::TrainData forkData() {
  return fsd::test::forkData(256);
}

train::TrainConfig config(const std::string& policy) {
  train::TrainConfig c = *train::preset("tiny", policy);
  c.episodes = 0;
  c.unk_rate = 0;
  c.checkpoint_every = 1000;
  return c;
}

// Teacher-forced next-action accuracy of a trained baseline over every waypoint.
int correct(bl::BaselineModel& m, const train::TrainData& data, const train::FrameStore& frames) {
  const int S = m.config().imageSize();
  int right = 0;
  for (int e = 0; e < int(data.episodes.size()); ++e) {
    const auto& ep = data.episodes[std::size_t(e)];
    const int L = ep.length();
    fsd::nn::Mat<float> images(3 * S * S, L), states(fsd::agent::fast::kStateDim, L);
    std::vector<int> previous;
    for (int t = 0; t < L; ++t) {
      images.col(t) = fsd::agent::slow::imageColumn<float>(frames.frame(e, t), S);
      m.normalization.state.normalize(ep.states[std::size_t(t)].data(), states.col(t).data());
      previous.push_back(t == 0 ? bl::kStartAction
                                : fsd::sim::actionId(ep.actions[std::size_t(t - 1)]));
    }
    const fsd::nn::Mat<float> logits =
        m.recurrent ? m.recurrent->forward({ep.tokens, images, states, previous})
                    : m.reactive->forward(ep.tokens, images, states);
    for (int t = 0; t < L; ++t) {
      Eigen::Index best = 0;
      logits.col(t).maxCoeff(&best);
      right += int(best) == fsd::sim::actionId(ep.actions[std::size_t(t)]);
    }
  }
  return right;
}

}  // namespace

TEST_CASE("seq2seq, cma and reactive learn to follow the fork instructions", "[gl]") {
  const train::TrainData data = forkData();
  std::vector<int> all;
  for (int i = 0; i < int(data.episodes.size()); ++i) all.push_back(i);
  for (const char* policy : {"seq2seq", "cma", "reactive"}) {
    INFO(policy);
    train::TrainConfig c = config(policy);
    c.stage1 = {600, 9, 3, 5e-3, 10, 1e-5, 1.0};
    fsd::test::TempDir dir(std::string("learn_") + policy);
    train::TrainOptions o;
    o.run_dir = dir / "run";
    o.threads = 2;
    auto r = train::trainBaseline(data, c, o);
    REQUIRE(r.finished);
    fsd::worlds::CameraConfig cam;
    cam.width = cam.height = r.model->config().imageSize();
    const auto frames = train::FrameStore::render(data, all, cam, 1);
    // 27 waypoints; reading the instruction is the only way past 15.
    CHECK(correct(*r.model, data, frames) >= 26);
    // The file is the model that was trained.
    bl::BaselineModel back = bl::BaselineModel::load(dir / "run/model.safetensors");
    CHECK(correct(back, data, frames) == correct(*r.model, data, frames));
  }
}

TEST_CASE("baseline training: the same bytes with 1 or 2 threads, and after a resume", "[gl]") {
  const train::TrainData data = forkData();
  for (const char* policy : {"cma", "reactive"}) {
    INFO(policy);
    train::TrainConfig c = config(policy);
    c.stage1.steps = 12;
    c.checkpoint_every = 5;
    fsd::test::TempDir dir(std::string("resume_") + policy);
    auto run = [&](const std::string& name, int threads, int stopAfter, bool resume) {
      train::TrainOptions o;
      o.run_dir = dir / name;
      o.threads = threads;
      o.stop_after = stopAfter;
      o.resume = resume;
      return train::trainBaseline(data, c, o);
    };
    REQUIRE(run("one", 1, 0, false).finished);
    REQUIRE(run("two", 2, 0, false).finished);
    const std::string one = fsd::test::slurp(dir / "one/model.safetensors");
    CHECK(one == fsd::test::slurp(dir / "two/model.safetensors"));
    const auto first = run("cut", 2, 7, false);
    CHECK_FALSE(first.finished);
    CHECK(first.steps == 7);
    REQUIRE(run("cut", 1, 0, true).finished);
    CHECK((fsd::test::slurp(dir / "cut/model.safetensors") == one));
  }
}

TEST_CASE("random: the stop probability is the train split's stops per action") {
  const train::TrainData data = forkData();
  fsd::test::TempDir dir("random");
  train::TrainOptions o;
  o.run_dir = dir / "run";
  const auto r = train::trainBaseline(data, config("random"), o);
  REQUIRE(r.finished);
  CHECK(r.steps == 0);
  CHECK(r.model->stopProbability() == Approx(9.0 / 27));
  CHECK(bl::BaselineModel::load(dir / "run/model.safetensors").stopProbability() ==
        Approx(9.0 / 27));
}

TEST_CASE("baseline configs: presets, round trip, and the policy checked") {
  for (const char* policy : {"random", "reactive", "seq2seq", "cma"})
    for (const std::string& name : train::presetNames()) {
      INFO(policy << " " << name);
      const auto c = train::preset(name, policy);
      REQUIRE(c);
      REQUIRE(c->baseline);
      CHECK(c->policy() == policy);
      CHECK(c->stage2.steps == 0);
      const train::TrainConfig back = train::parseTrainConfig(train::trainConfigJson(*c), "c");
      CHECK(train::trainConfigJson(back) == train::trainConfigJson(*c));
    }
  CHECK_FALSE(train::preset("default", "lstm"));
  // fsd's config has no baseline, and its JSON says nothing of one.
  CHECK(train::trainConfigJson(*train::preset("default")).find("baseline") == std::string::npos);
  const train::TrainData data = forkData();
  fsd::test::TempDir dir("mismatch");
  train::TrainOptions o;
  o.run_dir = dir / "run";
  CHECK_THROWS_WITH(train::requireTrainer("cma")(data, config("seq2seq"), o),
                    Catch::Contains("/baseline/policy: expected \"cma\""));
  CHECK_THROWS_WITH(train::requireTrainer("fsd")(data, config("seq2seq"), o),
                    Catch::Contains("/baseline"));
  CHECK_THROWS_WITH(
      train::parseTrainConfig(
          R"({"schema": "fsdvln.train_config/1", "baseline": {"policy": "cma", "dim": 2}})",
          "t.json"),
      Catch::Contains("t.json") && Catch::Contains("/baseline/dim"));
  CHECK_FALSE(std::filesystem::exists(dir / "run"));
}
