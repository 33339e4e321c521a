// The baselines' networks against finite differences, their step-by-step inference against the
// training pass, and their model files.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "../nn/grad_check.h"
#include "agent/baselines/baseline_model.h"
#include "agent/fast/state.h"
#include "core/error.h"
#include "core/files.h"

using namespace fsd::agent::baselines;
using fsd::nn::Rng;
using fsd::nn::test::GradCheck;
using fsd::nn::test::M;
using fsd::nn::test::randomize;
using fsd::nn::test::randomMat;
namespace fs = std::filesystem;

namespace {

Config tiny(Kind kind) {
  Config c;
  c.kind = kind;
  c.dim = 8;
  c.hidden = 8;
  c.image_size = 8;
  c.patch = 4;
  c.head_hidden = 8;
  c.slow.dim = 8;
  c.slow.heads = 2;
  c.slow.mlp_hidden = 16;
  c.slow.text_blocks = 1;
  c.slow.fusion_blocks = 1;
  c.slow.queries = 2;
  c.slow.image_size = 8;
  c.slow.patch = 4;
  return c;
}

EpisodeInputs<double> episode(Rng& rng, int L) {
  EpisodeInputs<double> in;
  in.tokens = {2, 5, 7, 6, 3};
  in.images = randomMat(rng, 3 * 8 * 8, L);
  in.states = randomMat(rng, fsd::agent::fast::kStateDim, L);
  in.previous = {kStartAction};
  for (int t = 1; t < L; ++t) in.previous.push_back(t % 8);
  return in;
}

fsd::instructions::Tokenizer vocab() {
  return fsd::instructions::Tokenizer::build({"fly north past the red tower", "climb and stop"});
}

}  // namespace

TEST_CASE("seq2seq and cma: every parameter's gradient against finite differences",
          "[baselines][grad]") {
  for (Kind kind : {Kind::Seq2Seq, Kind::Cma}) {
    INFO(toString(kind));
    RecurrentNet<double> net(tiny(kind), 9);
    Rng rng(7);
    net.init(rng);
    const auto params = net.params();
    randomize(params, rng);
    const EpisodeInputs<double> in = episode(rng, 4);
    GradCheck gc([&] { return net.forward(in); }, [&](const M& dy) { net.backward(dy); }, params);
    gc.run();
    gc.checkParams();
    fsd::nn::test::requireEveryGradientButKeyBiases(params);
  }
}

TEST_CASE("reactive: the slow system and the head against finite differences",
          "[baselines][grad]") {
  ReactiveNet<double> net(tiny(Kind::Reactive), 9);
  Rng rng(8);
  net.init(rng);
  const auto params = net.params();
  randomize(params, rng);
  const M images = randomMat(rng, 3 * 8 * 8, 3);
  const M states = randomMat(rng, fsd::agent::fast::kStateDim, 3);
  const std::vector<int> tokens = {2, 5, 7, 3};
  GradCheck gc([&] { return net.forward(tokens, images, states); },
               [&](const M& dy) { net.backward(dy); }, params);
  gc.run();
  gc.checkParams();
}

TEST_CASE("recurrent inference step by step gives the training pass's logits", "[baselines]") {
  for (Kind kind : {Kind::Seq2Seq, Kind::Cma}) {
    INFO(toString(kind));
    RecurrentNet<double> net(tiny(kind), 9);
    Rng rng(9);
    net.init(rng);
    randomize(net.params(), rng);
    const EpisodeInputs<double> in = episode(rng, 5);
    const M all = net.forward(in);
    net.begin(in.tokens);
    for (int t = 0; t < 5; ++t) {
      const M one = net.step(in.images.col(t), in.states.col(t), in.previous[std::size_t(t)]);
      REQUIRE((one - all.col(t)).cwiseAbs().maxCoeff() < 1e-12);
    }
    // A different previous action changes the next logits: the input is read.
    net.begin(in.tokens);
    const M a = net.step(in.images.col(0), in.states.col(0), kStartAction);
    net.begin(in.tokens);
    const M b = net.step(in.images.col(0), in.states.col(0), 3);
    REQUIRE((a - b).cwiseAbs().maxCoeff() > 1e-6);
  }
}

TEST_CASE("reactive inference gives the training pass's logits", "[baselines]") {
  ReactiveNet<double> net(tiny(Kind::Reactive), 9);
  Rng rng(10);
  net.init(rng);
  randomize(net.params(), rng);
  std::vector<std::uint8_t> bytes(8 * 8 * 3);
  for (auto& b : bytes) b = std::uint8_t(rng.integer(0, 255));
  const fsd::agent::slow::RgbView frame{bytes.data(), 8, 8, 0};
  const M state = randomMat(rng, fsd::agent::fast::kStateDim, 1);
  const std::vector<int> tokens = {2, 5, 7, 3};
  const M train = net.forward(tokens, fsd::agent::slow::imageColumn<double>(frame, 8), state);
  const M infer = net.logits(net.slow.encodeText(tokens), frame, state);
  REQUIRE((train - infer).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("baseline model files round-trip every kind and refuse bad ones", "[baselines]") {
  const fs::path dir = fs::temp_directory_path() / "fsdvln_test_baselines";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (Kind kind : {Kind::Random, Kind::Reactive, Kind::Seq2Seq, Kind::Cma}) {
    INFO(toString(kind));
    BaselineModel m = BaselineModel::initialized(tiny(kind), vocab(), 3);
    if (kind == Kind::Random) m.setStopProbability(0.05);
    const std::string path = (dir / (std::string(toString(kind)) + ".safetensors")).string();
    m.save(path);
    const BaselineModel back = BaselineModel::load(path);
    REQUIRE(back.kind() == kind);
    REQUIRE(configJson(back.config()) == configJson(m.config()));
    REQUIRE(back.parameterCount() == m.parameterCount());
    const std::string again = (dir / "again.safetensors").string();
    back.save(again);
    REQUIRE(fsd::readTextFile(again) == fsd::readTextFile(path));
    if (kind == Kind::Random) REQUIRE(back.stopProbability() == Approx(0.05));
  }
  // Not a baseline model: one line naming the file and what was expected.
  const std::string text = (dir / "text.safetensors").string();
  std::ofstream(text) << "hello";
  REQUIRE_THROWS_WITH(BaselineModel::load(text), Catch::Contains(text));
  BaselineModel r = BaselineModel::initialized(tiny(Kind::Random), vocab(), 3);
  r.setStopProbability(0);
  const std::string zero = (dir / "zero.safetensors").string();
  r.save(zero);
  REQUIRE_THROWS_WITH(BaselineModel::load(zero),
                      Catch::Contains("random.stop_probability: expected a probability"));
  REQUIRE_THROWS_WITH(
      parseConfig(R"({"schema": "fsdvln.baseline_config/1", "policy": "lstm"})", "c.json"),
      Catch::Contains("c.json") && Catch::Contains("/policy"));
  REQUIRE_THROWS_WITH(
      parseConfig(R"({"schema": "fsdvln.baseline_config/1", "policy": "cma", "hidden": 3})",
                  "c.json"),
      Catch::Contains("/hidden"));
  fs::remove_all(dir);
}
