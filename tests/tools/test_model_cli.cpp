// `fsdvln model init|info` and `play` with the fsd policy, end to end: a data set built by the
// command, an untrained model for its vocabulary, the model's summary, the one-line errors that
// write nothing, and an episode flown twice with the same bytes.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "run_command.h"

using fsd::test::countLines;
using fsd::test::runFsdvln;
using fsd::test::slurp;
namespace fs = std::filesystem;

namespace {

// A folder for this file's tests with a data set of the demo world (0.3 s) and a model for it.
const fs::path& scratch() {
  return fsd::test::demoScratch("model-cli");
}

std::string path(const std::string& rel) {
  return (scratch() / rel).string();
}

}  // namespace

TEST_CASE("model init writes a seeded model for the data set, model info summarises it",
          "[cli][model]") {
  const auto again = runFsdvln("model init --data " + path("ds") + " --out " +
                               path("again.safetensors") + " --seed 5");
  REQUIRE(again.exit_code == 0);
  CHECK(countLines(again.out) == 1);
  CHECK_THAT(again.out, Catch::StartsWith(path("again.safetensors") + ": untrained model for " +
                                          path("ds") + " ("));
  // The same seed gives the same bytes; the file stays within the 10 MB of the issue.
  CHECK(slurp(path("again.safetensors")) == slurp(path("m.safetensors")));
  CHECK(fs::file_size(path("m.safetensors")) <= 10'000'000u);

  const auto info = runFsdvln("model info " + path("m.safetensors"));
  REQUIRE(info.exit_code == 0);
  CHECK_THAT(info.out, Catch::StartsWith("model          " + path("m.safetensors") +
                                         " (fsdvln.agent_model/1)\nprovenance     "
                                         "{\"made_by\":\"init\",\"seed\":5}\n"));
  CHECK_THAT(info.out, Catch::Contains("\nslow           dim 128, heads 4, mlp_hidden 512, "));
  CHECK_THAT(info.out, Catch::Contains("diffusion.sample_steps 4\n"));
  CHECK_THAT(info.out, Catch::Contains("\nfast.dit       1023104   47."));
  CHECK_THAT(info.out, Catch::Contains("\nnormalization  source default, clip percentiles 1.0 to "
                                       "99.0\n"));
  CHECK_THAT(info.out, Catch::Contains("\nstate  since_turn_m 20.000 20.000    0.000 500.000\n"));

  const auto json = runFsdvln("model info --json " + path("m.safetensors"));
  REQUIRE(json.exit_code == 0);
  const auto doc = nlohmann::json::parse(json.out);
  CHECK(doc["schema"] == "fsdvln.model_info/1");
  CHECK(doc["provenance"]["seed"] == 5);
  CHECK(doc["config"]["fast"]["horizon"] == 1);
  const auto vocab = nlohmann::json::parse(slurp(path("ds/vocab.json")));
  CHECK(doc["vocab_size"] == vocab["tokens"].size());
  long long sum = 0;
  for (const auto& part : doc["parameters"]) sum += part["params"].get<long long>();
  CHECK(doc["total_parameters"] == sum);
  CHECK(doc["normalization"]["source"] == "default");
}

TEST_CASE("model init and info: bad inputs are one line, exit 1, nothing written", "[cli][model]") {
  const std::string out = path("bad.safetensors");
  const auto noData = runFsdvln("model init --data " + path("nowhere") + " --out " + out);
  CHECK(noData.exit_code == 1);
  CHECK(noData.err == "fsdvln: error: " + path("nowhere") +
                          "/vocab.json: cannot open: No such file or directory\n");
  CHECK_FALSE(fs::exists(out));

  std::ofstream(path("impossible.json"))
      << R"({"schema": "fsdvln.agent_config/1", "slow": {"dim": 130}})";
  const auto impossible = runFsdvln("model init --data " + path("ds") + " --out " + out +
                                    " --config " + path("impossible.json"));
  CHECK(impossible.exit_code == 1);
  CHECK(impossible.err == "fsdvln: error: " + path("impossible.json") +
                              ": /slow/dim: expected a multiple of heads (4), got 130\n");
  CHECK_FALSE(fs::exists(out));

  // An unknown config field is kept with a warning, as in every file.
  std::ofstream(path("small.json"))
      << R"({"schema": "fsdvln.agent_config/1", "fast": {"blocks": 2, "colour": "red"}})";
  const auto small = runFsdvln("model init --data " + path("ds") + " --out " +
                               path("small.safetensors") + " --config " + path("small.json"));
  CHECK(small.exit_code == 0);
  CHECK(small.err ==
        "fsdvln: warning: " + path("small.json") + ": /fast/colour: unknown field, kept\n");
  CHECK(fs::file_size(path("small.safetensors")) < fs::file_size(path("m.safetensors")));
}

TEST_CASE("model info: a truncated, corrupt or foreign file is one line, exit 1", "[cli][model]") {
  const std::string model = slurp(path("m.safetensors"));
  std::ofstream(path("truncated.safetensors"), std::ios::binary) << model.substr(0, 100);
  std::ofstream(path("corrupt.safetensors"), std::ios::binary)
      << model.substr(0, 8) + std::string(40, '#') + model.substr(48);
  // The two-tensor example of formats.md: a valid safetensors file that is no agent model.
  std::string other("\x98\0\0\0\0\0\0\0", 8);
  std::string header =
      R"({"__metadata__":{"format":"pt"},"bias":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
      R"("weight":{"dtype":"F32","shape":[2,2],"data_offsets":[8,24]}})";
  header.resize(152, ' ');
  other += header + std::string(24, '\0');
  std::ofstream(path("other.safetensors"), std::ios::binary) << other;
  for (const char* name : {"truncated", "corrupt", "other"}) {
    INFO(name);
    const std::string file = path(std::string(name) + ".safetensors");
    const auto r = runFsdvln("model info " + file);
    CHECK(r.exit_code == 1);
    CHECK(r.out.empty());
    CHECK(countLines(r.err) == 1);
    CHECK_THAT(r.err, Catch::StartsWith("fsdvln: error: " + file + ": "));
    if (std::string(name) == "other") {
      CHECK_THAT(r.err, Catch::Contains("expected \"fsdvln\": \"fsdvln.agent_model/1\" (an "
                                        "agent model file), got no \"fsdvln\" entry"));
    }
  }
}

TEST_CASE("play flies a data set episode with the untrained model, twice the same bytes",
          "[cli][gl][model]") {
  std::ofstream(path("fly.json")) << R"({"schema": "fsdvln.scenario/1", "policy": "fsd",
      "model": "m.safetensors", "max_steps": 6, "dump": {"depth": false},
      "episode": {"file": "ds/train.jsonl", "index": 1}})";
  const auto a = runFsdvln("play " + path("fly.json") + " --out " + path("run-a"));
  INFO(a.err);
  REQUIRE(a.exit_code == 0);
  CHECK_THAT(a.out, Catch::StartsWith("play: "));
  const auto b = runFsdvln("play " + path("fly.json") + " --out " + path("run-b"));
  REQUIRE(b.exit_code == 0);
  CHECK(a.out.substr(0, a.out.find("; dump in")) == b.out.substr(0, b.out.find("; dump in")));
  auto fa = fsd::test::folderFiles(path("run-a")), fb = fsd::test::folderFiles(path("run-b"));
  REQUIRE(fa.count("timing.jsonl") == 1);
  fa.erase("timing.jsonl");
  fb.erase("timing.jsonl");
  CHECK(fa == fb);
  CHECK(fa.count("metrics.json") == 1);
}

TEST_CASE("play: --seed reseeds the policy, a model for another vocabulary writes nothing",
          "[cli][gl][model]") {
  std::ofstream(path("seeded.json")) << R"({"schema": "fsdvln.scenario/1", "policy": "fsd",
      "model": "m.safetensors", "max_steps": 3, "seed": 4,
      "episode": {"file": "ds/train.jsonl", "index": 2}})";
  const auto seeded = runFsdvln("play " + path("seeded.json") + " --seed 9 --out " + path("run-c"));
  CHECK(seeded.exit_code == 0);
  CHECK(fs::exists(path("run-c/timing.jsonl")));
  fs::create_directories(path("foreign"));
  {
    std::string vocab = slurp(path("ds/vocab.json"));
    vocab.replace(vocab.find("\"the\""), 5, "\"thee\"");
    std::ofstream(path("foreign/vocab.json")) << vocab;
    fs::copy_file(path("ds/train.jsonl"), path("foreign/train.jsonl"));
    fs::copy(path("ds/worlds"), path("foreign/worlds"));
  }
  std::ofstream(path("foreign.json")) << R"({"schema": "fsdvln.scenario/1", "policy": "fsd",
      "model": "m.safetensors", "episode": {"file": "foreign/train.jsonl"}})";
  const auto refused = runFsdvln("play " + path("foreign.json") + " --out " + path("run-d"));
  CHECK(refused.exit_code == 1);
  CHECK(refused.err == "fsdvln: error: " + path("m.safetensors") + ": vocabulary differs from " +
                           path("foreign/vocab.json") +
                           "'s: token 5 is \"the\" in the model, \"thee\" in " +
                           path("foreign/vocab.json") + "\n");
  CHECK_FALSE(fs::exists(path("run-d")));
}
