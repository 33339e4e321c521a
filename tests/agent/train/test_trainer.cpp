#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "agent/model/config_json.h"
#include "agent/train/accuracy.h"
#include "agent/train/frames.h"
#include "agent/train/trainer.h"
#include "core/error.h"
#include "fork_data.h"
#include "support/support.h"
#include "worlds/world_json.h"

namespace train = fsd::agent::train;
using fsd::sim::Action;

using fsd::test::forkData;

namespace {

train::TrainConfig learningConfig() {
  train::TrainConfig c = *train::preset("tiny");
  c.episodes = 0;
  c.unk_rate = 0;
  c.stage1 = {300, 9, 3, 3e-3, 20, 1e-5, 1.0};
  c.stage2 = {100, 9, 3, 1e-3, 10, 1e-5, 1.0};
  c.checkpoint_every = 1000;
  return c;
}

std::vector<int> allEpisodes(const train::TrainData& d) {
  std::vector<int> v;
  for (int i = 0; i < int(d.episodes.size()); ++i) v.push_back(i);
  return v;
}

}  // namespace

TEST_CASE("a trained model follows the instruction that tells equal starts apart", "[gl]") {
  const train::TrainConfig config = learningConfig();
  const train::TrainData data = forkData(config.model.slow.max_text_tokens);
  fsd::test::TempDir dir("learn");
  train::TrainOptions o;
  o.run_dir = dir / "run";
  const train::TrainResult r = train::trainModel(data, config, o);
  REQUIRE(r.finished);
  const std::vector<int> all = allEpisodes(data);
  fsd::worlds::CameraConfig cam;
  cam.width = cam.height = config.model.slow.image_size;
  const auto frames = train::FrameStore::render(data, all, cam, 1);
  train::AccuracyOptions ao;
  ao.frames = &frames;
  ao.seed = 3;
  const auto read = train::teacherForcedAccuracy(r.model, data, all, ao);
  ao.blank_instruction = true;
  const auto blind = train::teacherForcedAccuracy(r.model, data, all, ao);
  INFO("with the instruction " << read.correct << "/" << read.samples << ", blanked "
                               << blind.correct << "/" << blind.samples);
  CHECK(read.samples == 27);
  CHECK(read.rate() >= 0.95);
  CHECK(blind.rate() < 0.60);
  // Threads change nothing; several seeds per waypoint measure the sampling's spread.
  ao.blank_instruction = false;
  ao.seeds = 4;
  const auto one = train::teacherForcedAccuracy(r.model, data, all, ao);
  ao.threads = 2;
  const auto two = train::teacherForcedAccuracy(r.model, data, all, ao);
  CHECK(one.samples == 108);
  CHECK(one.correct == two.correct);
  CHECK(one.agreement == two.agreement);
  CHECK(one.spread == two.spread);
  CHECK(one.agreement > 0.25);
  CHECK(one.agreement <= 1);
  CHECK(one.spread[0] >= 0);
}

TEST_CASE("training gives the same weights with 1 or 2 threads, and after a resume", "[gl]") {
  train::TrainConfig config = *train::preset("tiny");
  config.episodes = 0;
  config.stage1.steps = 12;
  config.stage2.steps = 8;
  config.checkpoint_every = 5;
  const train::TrainData data = forkData(config.model.slow.max_text_tokens);
  fsd::test::TempDir dir("resume");
  auto run = [&](const std::string& name, int threads, int stopAfter, bool resume) {
    train::TrainOptions o;
    o.run_dir = dir / name;
    o.threads = threads;
    o.stop_after = stopAfter;
    o.resume = resume;
    return train::trainModel(data, config, o);
  };
  REQUIRE(run("one", 1, 0, false).finished);
  REQUIRE(run("two", 2, 0, false).finished);
  const std::string one = fsd::test::slurp(dir / "one/model.safetensors");
  CHECK(one == fsd::test::slurp(dir / "two/model.safetensors"));
  // Cut inside stage 1 (step 7, after the checkpoint of step 5 and one of its own), at the
  // stage boundary (12) and inside stage 2 (15): each resumed run ends with the same bytes.
  for (int cut : {7, 12, 15}) {
    const std::string name = "cut" + std::to_string(cut);
    const auto first = run(name, 2, cut, false);
    CHECK_FALSE(first.finished);
    CHECK(first.steps == cut);
    CHECK_FALSE(std::filesystem::exists(dir / (name + "/model.safetensors")));
    REQUIRE(run(name, 1, 0, true).finished);
    INFO("cut at step " << cut);
    CHECK((fsd::test::slurp(dir / (name + "/model.safetensors")) == one));
    // loss.csv holds every logged step once, as the uninterrupted run's does.
    const std::string a = fsd::test::slurp(dir / "one/loss.csv"),
                      b = fsd::test::slurp(dir / (name + "/loss.csv"));
    CHECK(std::count(a.begin(), a.end(), '\n') == std::count(b.begin(), b.end(), '\n'));
  }
}

TEST_CASE("a run refuses an existing folder, a resume without a run, and a changed config",
          "[gl]") {
  train::TrainConfig config = *train::preset("tiny");
  config.episodes = 0;
  config.stage1.steps = 3;
  config.stage2.steps = 0;
  const train::TrainData data = forkData(config.model.slow.max_text_tokens);
  fsd::test::TempDir dir("refuse");
  train::TrainOptions o;
  o.run_dir = dir.str();
  CHECK_THROWS_WITH(train::trainModel(data, config, o), Catch::Contains("exists"));
  o.run_dir = dir / "none";
  o.resume = true;
  CHECK_THROWS_WITH(train::trainModel(data, config, o), Catch::Contains("nothing to resume"));
  o.resume = false;
  o.run_dir = dir / "run";
  o.stop_after = 2;
  REQUIRE_FALSE(train::trainModel(data, config, o).finished);
  config.seed = 99;
  o.resume = true;
  o.stop_after = 0;
  CHECK_THROWS_WITH(train::trainModel(data, config, o), Catch::Contains("differs"));
}

TEST_CASE("waypoints are drawn by weight, the same for a step whatever came before") {
  const train::TrainConfig config = learningConfig();
  const train::TrainData data = forkData(config.model.slow.max_text_tokens);
  const std::vector<int> all = allEpisodes(data);
  const auto a = train::drawBatch(data, all, config, 4, 2, 7, 5);
  const auto b = train::drawBatch(data, all, config, 4, 2, 7, 5);
  REQUIRE(a.size() == 4);
  for (std::size_t g = 0; g < a.size(); ++g) {
    REQUIRE(a[g].size() == 2);
    CHECK(a[g][0].episode == b[g][0].episode);
    CHECK(a[g][0].t == b[g][0].t);
    CHECK(a[g][0].t != a[g][1].t);  // without replacement in an episode of 3
  }
  // Every episode once per epoch of 9 groups.
  std::set<int> seen;
  for (int step = 0; step < 3; ++step)
    for (const auto& g : train::drawBatch(data, all, config, 3, 1, 7, step))
      seen.insert(g[0].episode);
  CHECK(seen.size() == 9);
  // The stop (weight 4 of 4 + 1 + 1) is drawn about 2/3 of the time for one waypoint.
  int stops = 0;
  for (int step = 0; step < 300; ++step)
    for (const auto& g : train::drawBatch(data, all, config, 1, 1, 11, step))
      if (g[0].t == 2) ++stops;
  CHECK(stops > 170);
  CHECK(stops < 230);
}

TEST_CASE("TW-MSE weights grow with the step, MSE's do not") {
  train::TrainConfig c;
  CHECK(train::timeWeight(c, 0, 11) == 1);
  CHECK(train::timeWeight(c, 5, 11) == Approx(1.5));
  CHECK(train::timeWeight(c, 10, 11) == Approx(2));
  c.loss = train::Loss::Mse;
  CHECK(train::timeWeight(c, 10, 11) == 1);
}

TEST_CASE("the normalisation is fitted to the training waypoints") {
  const train::TrainData data = forkData(256);
  const auto n = train::fitNormalization(data, "fork");
  // forward_m over 27 actions: 3 forward_9 first actions + 3 second ones = 6 x 9 m.
  CHECK(n.action.mean[0] == Approx(6 * 9.0 / 27));
  CHECK(n.source == "fork");
  // Every primitive survives the clip range.
  CHECK(n.action.high[0] >= 9);
  CHECK(n.action.low[1] <= -30);
}

TEST_CASE("training configs: presets, round trip and one-line errors") {
  for (const std::string& p : train::presetNames()) {
    const auto c = train::preset(p);
    REQUIRE(c);
    const train::TrainConfig back = train::parseTrainConfig(train::trainConfigJson(*c), "c.json");
    CHECK(train::trainConfigJson(back) == train::trainConfigJson(*c));
  }
  const std::string head = R"({"schema": "fsdvln.train_config/1", )";
  CHECK_THROWS_WITH(train::parseTrainConfig(head + R"("stage1": {"steps": -1}})", "c.json"),
                    "c.json: /stage1/steps: expected an integer from 0 to 10000000, got -1");
  CHECK_THROWS_WITH(train::parseTrainConfig(head + R"("loss": "l1"})", "c.json"),
                    Catch::Contains("/loss: expected one of tw_mse, mse"));
  CHECK_THROWS_WITH(train::parseTrainConfig(head + R"("preset": "huge"})", "c.json"),
                    Catch::Contains("/preset: expected one of tiny, default, long"));
  CHECK_THROWS_WITH(
      train::parseTrainConfig(head + R"("model": {"fast": {"horizon": 3}}})", "c.json"),
      Catch::Contains("c.json: /model/fast/horizon: expected 1, 2 or 4"));
  CHECK_THROWS_WITH(
      train::parseTrainConfig(head + R"("stage1": {"lr": 0.1, "min_lr": 0.5}})", "c.json"),
      Catch::Contains("/stage1/min_lr: expected at most lr"));
}

TEST_CASE("stage 2 through LoRA adapters trains only them and merges them into the model", "[gl]") {
  train::TrainConfig config = *train::preset("tiny");
  config.episodes = 0;
  config.stage1.steps = 6;
  config.stage2.steps = 6;
  config.stage2_lora = true;
  const train::TrainData data = forkData(config.model.slow.max_text_tokens);
  fsd::test::TempDir dir("lora");
  train::TrainOptions o;
  o.run_dir = dir / "run";
  train::TrainResult r = train::trainModel(data, config, o);
  REQUIRE(r.finished);
  // Merged: the file has the base names only, and loads as any model.
  auto back = fsd::agent::model::FsdModel::load(dir / "run/model.safetensors");
  for (const auto& p : back.net.params()) CHECK(p.name.find("lora") == std::string::npos);
  CHECK(back.parameterCount() == r.model.parameterCount());
  // Stage 2 moved the DiT's attention (through the adapters) and nothing of the slow system.
  o.run_dir = dir / "stage1";
  config.stage2.steps = 0;
  train::TrainResult s1 = train::trainModel(data, config, o);
  auto a = r.model.net.params(), b = s1.model.net.params();
  REQUIRE(a.size() == b.size());
  bool attnMoved = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool same = a[i].param->value == b[i].param->value;
    if (a[i].name.rfind("slow.", 0) == 0 || a[i].name.find("mlp") != std::string::npos) {
      INFO(a[i].name);
      CHECK(same);
    }
    if (a[i].name.find("fast.dit.blocks.0.attn.q.weight") != std::string::npos) attnMoved = !same;
  }
  CHECK(attnMoved);
}

TEST_CASE("trainable policies by name") {
  CHECK(train::trainerNames() ==
        std::vector<std::string>{"cma", "fsd", "random", "reactive", "seq2seq"});
  CHECK_NOTHROW(train::requireTrainer("fsd"));
  CHECK_THROWS_WITH(train::requireTrainer("lstm"),
                    "no trainable policy 'lstm' (registered: cma, fsd, random, reactive, seq2seq)");
  CHECK_THROWS_WITH(train::registerTrainer("fsd", train::requireTrainer("fsd")),
                    "trainer 'fsd' registered twice");
}

TEST_CASE(
    "staleness-aware stage 2 from --init: the model's sizes and statistics, its slow "
    "system untouched, another fast system than the same fine-tune on fresh VL_sf [gl]") {
  train::TrainConfig config = *train::preset("tiny");
  config.episodes = 0;
  config.stage1.steps = 8;
  config.stage2.steps = 0;
  const train::TrainData data = forkData(config.model.slow.max_text_tokens);
  fsd::test::TempDir dir("stale");
  train::TrainOptions o;
  o.run_dir = dir / "base";
  train::TrainResult base = train::trainModel(data, config, o);
  REQUIRE(base.finished);
  const std::string baseFile = dir / "base/model.safetensors";

  train::TrainConfig tune = *train::preset("default");  // other sizes: --init replaces them
  tune.episodes = 0;
  tune.stage1.steps = 0;
  tune.stage2 = {8, 3, 3, 1e-3, 2, 1e-5, 1.0};
  tune = train::withInit(tune, baseFile);
  CHECK(fsd::agent::model::configToJson(tune.model) ==
        fsd::agent::model::configToJson(base.model.config()));
  o.run_dir = dir / "fresh";
  train::TrainResult fresh = train::trainModel(data, tune, o);
  tune.stage2_stale_rate = 1;
  o.run_dir = dir / "stale";
  train::TrainResult stale = train::trainModel(data, tune, o);
  REQUIRE(fresh.finished);
  REQUIRE(stale.finished);
  CHECK(stale.model.normalization.action.mean == base.model.normalization.action.mean);
  const auto a = stale.model.net.params(), b = fresh.model.net.params(),
             c = base.model.net.params();
  bool fastDiffers = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].name.rfind("slow.", 0) == 0) {
      INFO(a[i].name);
      CHECK(a[i].param->value == c[i].param->value);
    } else if (a[i].param->value != b[i].param->value) {
      fastDiffers = true;
    }
  }
  CHECK(fastDiffers);
  // The provenance names the model it started from and the staleness.
  const auto prov = nlohmann::json::parse(stale.model.provenance);
  CHECK(prov["init"] == baseFile);
  CHECK(prov["init_sha256"].get<std::string>().size() == 64);
  CHECK(prov["stage2_stale_rate"] == 1.0);
  // Its config says so, and reads back.
  const std::string text = train::trainConfigJson(tune);
  CHECK(text.find("\"stage2_stale_rate\"") != std::string::npos);
  CHECK(train::trainConfigJson(train::parseTrainConfig(text, "c.json")) == text);
  CHECK(train::trainConfigJson(*train::preset("default")).find("stale") == std::string::npos);
  // A config whose /model differs from the model's is refused.
  train::TrainConfig wrong = tune;
  wrong.model.fast.dim *= 2;
  o.run_dir = dir / "wrong";
  CHECK_THROWS_WITH(train::trainModel(data, wrong, o),
                    Catch::Contains("differs from the config of"));
  const std::string head = R"({"schema": "fsdvln.train_config/1", )";
  CHECK_THROWS_WITH(
      train::parseTrainConfig(head + R"("stage2_stale_rate": 2})", "c.json"),
      Catch::Contains("/stage2_stale_rate: expected a number from 0.0 to 1.0, got 2"));
  CHECK_THROWS_WITH(train::parseTrainConfig(head + R"("stage2_stale_steps": 0})", "c.json"),
                    Catch::Contains("/stage2_stale_steps: expected an integer from 1 to 64"));
}
