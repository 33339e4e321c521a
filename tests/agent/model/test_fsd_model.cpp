// The model file: one safetensors file for both systems with config, statistics and
// vocabulary; byte-identical round trips, the default size, and every bad file as one line.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "agent/model/fsd_model.h"
#include "agent/nn/safetensors.h"
#include "agent/slow/vlsf_buffer.h"
#include "core/error.h"
#include "model_test_util.h"
#include "support/support.h"

using namespace fsd::agent::model;
using fsd::test::TempDir;

namespace {

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string loadError(const std::string& path) {
  try {
    FsdModel::load(path);
  } catch (const fsd::Error& e) {
    return e.what();
  }
  return "no error";
}

// The file with one metadata entry replaced.
void rewriteMetadata(const std::string& from, const std::string& to, const std::string& key,
                     const std::string& value) {
  fsd::nn::SafetensorsData d = fsd::nn::readSafetensors(from);
  d.metadata[key] = value;
  fsd::nn::writeSafetensors(to, d);
}

std::vector<std::uint8_t> grey(int size, std::uint8_t v) {
  return std::vector<std::uint8_t>(std::size_t(size * size * 3), v);
}

}  // namespace

TEST_CASE("Save, load, save: the same bytes, the same model", "[model][file]") {
  TempDir dir("model");
  const FsdModel m = FsdModel::initialized(test::tinyConfig(), test::smallVocab(), 7);
  m.save(dir / "a.safetensors");
  const FsdModel back = FsdModel::load(dir / "a.safetensors");
  back.save(dir / "b.safetensors");
  REQUIRE(readBytes(dir / "a.safetensors") == readBytes(dir / "b.safetensors"));
  REQUIRE(configJson(back.config()) == configJson(m.config()));
  REQUIRE(back.vocab.toJson() == m.vocab.toJson());
  REQUIRE(back.provenance == "{\"made_by\":\"init\",\"seed\":7}");
  REQUIRE(back.parameterCount() == m.parameterCount());
  // Python's safetensors sees PyTorch-style names and our metadata.
  const auto data = fsd::nn::readSafetensors(dir / "a.safetensors");
  REQUIRE(data.metadata.at("fsdvln") == kModelSchema);
  REQUIRE(data.metadata.at("format") == "pt");
  std::set<std::string> names;
  for (const auto& t : data.tensors) names.insert(t.name);
  for (const char* n : {"slow.tok_embed.weight", "slow.queries", "slow.patch_embed.proj.weight",
                        "slow.fusion_blocks.0.cross_attn.q.weight", "fast.sed.fc1.weight",
                        "fast.aed.action.fc1.weight", "fast.aed.history_pos.weight",
                        "fast.dit.t_embedder.mlp.0.weight", "fast.dit.blocks.1.attn.q.weight",
                        "fast.dit.final_layer.linear.weight", "fast.add.fc2.bias"})
    REQUIRE(names.count(n) == 1);
}

TEST_CASE("Seeded initialisation: the same seed gives the same file", "[model][file]") {
  TempDir dir("model-seed");
  FsdModel::initialized(test::tinyConfig(), test::smallVocab(), 3).save(dir / "a");
  FsdModel::initialized(test::tinyConfig(), test::smallVocab(), 3).save(dir / "b");
  FsdModel::initialized(test::tinyConfig(), test::smallVocab(), 4).save(dir / "c");
  REQUIRE(readBytes(dir / "a") == readBytes(dir / "b"));
  REQUIRE(readBytes(dir / "a") != readBytes(dir / "c"));
}

TEST_CASE("Default sizes: parameters per part and a file of at most 10 MB", "[model][file]") {
  TempDir dir("model-default");
  const FsdModel m = FsdModel::initialized(Config{}, test::smallVocab(), 1);
  std::int64_t sum = 0;
  std::vector<std::string> parts;
  for (const auto& p : m.parameterCounts()) {
    REQUIRE(p.params > 0);
    sum += p.params;
    parts.push_back(p.part);
  }
  REQUIRE(parts == std::vector<std::string>{"slow.text", "slow.vision", "slow.fusion", "fast.sed",
                                            "fast.aed", "fast.dit", "fast.add"});
  REQUIRE(sum == m.parameterCount());
  m.save(dir / "m.safetensors");
  const auto bytes = std::filesystem::file_size(dir / "m.safetensors");
  INFO("parameters " << sum << ", file " << bytes << " bytes");
  REQUIRE(bytes <= 10u * 1000 * 1000);
  // A 30k data set's vocabulary (152 words) leaves room: each 1000 more words is 0.5 MB.
  REQUIRE(bytes < 9u * 1000 * 1000);
}

TEST_CASE("Bad model files are one-line errors naming the file and the field", "[model][file]") {
  TempDir dir("model-bad");
  const std::string good = dir / "good.safetensors";
  FsdModel::initialized(test::tinyConfig(), test::smallVocab(), 2).save(good);
  const std::string bytes = readBytes(good);

  SECTION("missing") {
    REQUIRE(loadError(dir / "none") == dir / "none" + ": cannot open: No such file or directory");
  }
  SECTION("truncated") {
    const std::string p = dir / "cut.safetensors";
    writeBytes(p, bytes.substr(0, bytes.size() - 100));
    REQUIRE_THROWS_AS(FsdModel::load(p), fsd::Error);
    REQUIRE_THAT(loadError(p), Catch::StartsWith(p + ": truncated"));
    writeBytes(p, bytes.substr(0, 5));
    REQUIRE_THAT(loadError(p), Catch::StartsWith(p + ": truncated"));
  }
  SECTION("corrupt header") {
    const std::string p = dir / "corrupt.safetensors";
    std::string b = bytes;
    b[20] = '\x01';
    writeBytes(p, b);
    REQUIRE_THAT(loadError(p), Catch::StartsWith(p + ": corrupt"));
  }
  SECTION("not an agent model") {
    const std::string p = dir / "dit.safetensors";
    fsd::nn::Parameter<float> w;
    w.resize({2, 2});
    fsd::nn::saveModel(p, {{"blocks.0.attn.q.weight", &w}});
    REQUIRE(loadError(p) == p + ": __metadata__: expected \"fsdvln\": \"fsdvln.agent_model/1\" "
                                "(an agent model file), got no \"fsdvln\" entry");
    rewriteMetadata(good, p, "fsdvln", "fsdvln.agent_model/9");
    REQUIRE(loadError(p) == p + ": __metadata__/fsdvln: expected \"fsdvln.agent_model/1\", got "
                                "\"fsdvln.agent_model/9\"");
  }
  SECTION("another architecture: the tensors do not fit the config") {
    const std::string p = dir / "other.safetensors";
    Config other = test::tinyConfig();
    other.fast.history = 3;
    rewriteMetadata(good, p, "config", configJson(other));
    REQUIRE(loadError(p) == p + ": tensor \"fast.aed.history_pos.weight\" has shape [2, 8], the "
                                "model expects [3, 8]");
    Config wider = test::tinyConfig();
    wider.slow.dim = 16;
    wider.fast.dim = 16;
    rewriteMetadata(good, p, "config", configJson(wider));
    REQUIRE_THAT(loadError(p), Catch::StartsWith(p + ": tensor \""));
    // A model of the default sizes read as the tiny one.
    FsdModel::initialized(Config{}, test::smallVocab(), 2).save(dir / "big.safetensors");
    rewriteMetadata(dir / "big.safetensors", p, "config", configJson(test::tinyConfig()));
    REQUIRE_THAT(loadError(p), Catch::Contains("the model expects"));
  }
  SECTION("an impossible config in the metadata") {
    const std::string p = dir / "impossible.safetensors";
    std::string text = configJson(test::tinyConfig());
    text.replace(text.find("\"heads\":2"), 9, "\"heads\":3");
    rewriteMetadata(good, p, "config", text);
    REQUIRE(loadError(p) == p + " (metadata \"config\"): /slow/heads: expected a divisor of dim "
                                "(8), got 3");
  }
  SECTION("a vocabulary that does not fit the token embedding") {
    const std::string p = dir / "vocab.safetensors";
    auto bigger =
        fsd::instructions::Tokenizer::build({"one two three four five six seven eight "
                                             "nine ten eleven twelve thirteen fourteen "
                                             "fifteen sixteen seventeen eighteen"});
    rewriteMetadata(good, p, "vocab", bigger.toJson());
    REQUIRE_THAT(loadError(p),
                 Catch::StartsWith(p + ": tensor \"slow.tok_embed.weight\" has shape"));
    rewriteMetadata(good, p, "vocab", "{\"schema\": \"fsdvln.vocab/1\"}");
    REQUIRE_THAT(loadError(p), Catch::StartsWith(p + " (metadata \"vocab\"): /tokens: expected"));
  }
  SECTION("bad statistics or provenance") {
    const std::string p = dir / "stats.safetensors";
    rewriteMetadata(good, p, "normalization", "[]");
    REQUIRE(loadError(p) == p + " (metadata \"normalization\"): /: expected an object, got an "
                                "array of 0 items");
    rewriteMetadata(good, p, "provenance", "7");
    REQUIRE(loadError(p) == p + " (metadata \"provenance\"): expected a JSON object");
    fsd::nn::SafetensorsData d = fsd::nn::readSafetensors(good);
    d.metadata.erase("vocab");
    fsd::nn::writeSafetensors(p, d);
    REQUIRE(loadError(p) == p + ": __metadata__: expected a \"vocab\" entry, got none");
  }
  SECTION("saving into a missing folder writes nothing") {
    const FsdModel m = FsdModel::load(good);
    REQUIRE_THROWS_AS(m.save(dir / "no/such/folder/m.safetensors"), fsd::Error);
    REQUIRE_FALSE(std::filesystem::exists(dir / "no"));
  }
}

TEST_CASE("Instructions as token ids, and the vocabulary check", "[model]") {
  const FsdModel m = FsdModel::initialized(test::tinyConfig(), test::smallVocab(), 1);
  const auto ids = m.tokenize("Turn left at the red tower.");
  REQUIRE(ids.front() == fsd::instructions::Tokenizer::kBos);
  REQUIRE(ids.back() == fsd::instructions::Tokenizer::kEos);
  REQUIRE(ids.size() == 9);
  const auto cut = m.tokenize("fly fly fly fly fly fly fly fly fly fly fly fly fly fly fly");
  REQUIRE(int(cut.size()) == m.config().slow.max_text_tokens);
  REQUIRE(cut.back() == fsd::instructions::Tokenizer::kEos);
  m.checkVocabulary(test::smallVocab(), "m", "data");
  REQUIRE_THROWS_WITH(
      m.checkVocabulary(fsd::instructions::Tokenizer::build({"fly"}), "m", "data/vocab.json"),
      Catch::StartsWith("m: vocabulary differs from data/vocab.json's: "));
}

TEST_CASE("An untrained model runs both systems end to end, deterministically", "[model]") {
  const FsdModel m = FsdModel::initialized(Config{}, test::smallVocab(), 5);
  const auto& sc = m.config().slow;
  const auto text = m.net.slow.encodeText(m.tokenize("Rise to 20 metres and turn left."));
  fsd::agent::slow::VlsfBuffer buffer(sc.dim, sc.queries);
  auto infer = m.fastInference();
  std::vector<fsd::sim::Action> first;
  for (int run = 0; run < 2; ++run) {
    std::vector<fsd::sim::Action> actions;
    for (int step = 0; step < 3; ++step) {
      const auto pixels = grey(sc.image_size, std::uint8_t(60 + 40 * step));
      const fsd::nn::Mat<float> vl =
          m.net.slow.encodeFrame(text, {pixels.data(), sc.image_size, sc.image_size, 0});
      buffer.publish(vl, step, 0.5 * step);
      fsd::agent::slow::VlsfSnapshot snap;
      REQUIRE(buffer.read(snap));
      if (snap.version != infer.contextVersion()) infer.setContext(snap.tokens, snap.version);
      const auto chunk = infer.sample({}, actions, fsd::mixSeed(11, std::uint64_t(step)));
      REQUIRE(chunk.actions.size() == 1);
      actions.push_back(chunk.actions[0]);
    }
    if (run == 0)
      first = actions;
    else
      REQUIRE(actions == first);
  }
}
