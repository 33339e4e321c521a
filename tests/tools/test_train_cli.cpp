// `fsdvln train` and `fsdvln model accuracy` end to end: the tiny preset on the demo data set,
// a kill and a resume, and the bad inputs.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "run_command.h"

namespace fs = std::filesystem;
using fsd::test::runFsdvln;

TEST_CASE("train: the tiny preset, stopped and resumed, ends with the uninterrupted bytes [gl]") {
  const fsd::test::TempDir dir("train-cli");
  REQUIRE(fsd::test::makeDemoDatasetAndModel(dir.path()) == "");
  const std::string ds = dir / "ds";
  const auto whole =
      runFsdvln("train --data " + ds + " --preset tiny --quiet --out " + (dir / "a"));
  INFO(whole.err);
  REQUIRE(whole.exit_code == 0);
  CHECK(whole.out.find("model.safetensors: 160 steps, final loss") != std::string::npos);
  for (const char* f : {"train_config.json", "loss.csv", "model.safetensors"})
    CHECK(fs::exists(dir / (std::string("a/") + f)));
  CHECK_FALSE(fs::exists(dir / "a/checkpoint.safetensors"));

  const auto cut = runFsdvln("train --data " + ds +
                             " --preset tiny --quiet --stop-after 70 --out " + (dir / "b"));
  REQUIRE(cut.exit_code == 0);
  CHECK(cut.out.find("stopped after step 70") != std::string::npos);
  CHECK(fs::exists(dir / "b/checkpoint.safetensors"));
  const auto again =
      runFsdvln("train --data " + ds + " --preset tiny --quiet --out " + (dir / "b"));
  CHECK(again.exit_code == 1);
  CHECK(again.err.find("exists; train into a new folder, or pass --resume") != std::string::npos);
  const auto resumed = runFsdvln(
      "train --data " + ds + " --preset tiny --quiet --resume --threads 1 --out " + (dir / "b"));
  REQUIRE(resumed.exit_code == 0);
  CHECK(fsd::test::slurp(dir / "a/model.safetensors") ==
        fsd::test::slurp(dir / "b/model.safetensors"));

  // The trained model reports its provenance and flies the accuracy check.
  const auto info = runFsdvln("model info " + (dir / "a/model.safetensors"));
  CHECK(info.out.find("\"made_by\":\"fsdvln train\"") != std::string::npos);
  const auto acc = runFsdvln("model accuracy " + (dir / "a/model.safetensors") + " --data " + ds +
                             "/val_seen.jsonl --seeds 3 --json");
  INFO(acc.err);
  REQUIRE(acc.exit_code == 0);
  CHECK(acc.out.find("\"schema\":\"fsdvln.accuracy/1\"") != std::string::npos);
  CHECK(acc.out.find("\"seeds\":3") != std::string::npos);
}

TEST_CASE("train refuses bad inputs with one line and writes nothing") {
  const fsd::test::TempDir dir("train-bad");
  const auto noSplit = runFsdvln("train --data " + dir.str() + " --out " + (dir / "run"));
  CHECK(noSplit.exit_code == 1);
  CHECK(noSplit.err.find("expected a data set folder with a train split (train.jsonl)") !=
        std::string::npos);
  CHECK_FALSE(fs::exists(dir / "run"));
  const auto preset = runFsdvln("train --data x --out y --preset huge");
  CHECK(preset.exit_code == 2);
  CHECK(preset.err.find("--preset") != std::string::npos);
  const auto threads = runFsdvln("train --data x --out y --threads 0");
  CHECK(threads.exit_code == 2);
  std::ofstream(dir / "bad.json")
      << R"({"schema": "fsdvln.train_config/1", "stage1": {"steps": -3}})";
  const auto config = runFsdvln("train --data x --out y --config " + (dir / "bad.json"));
  CHECK(config.exit_code == 1);
  CHECK(
      config.err.find("bad.json: /stage1/steps: expected an integer from 0 to 10000000, got -3") !=
      std::string::npos);
  const auto both =
      runFsdvln("train --data x --out y --preset tiny --config " + (dir / "bad.json"));
  CHECK(both.exit_code == 2);
  const auto resume = runFsdvln("train --data x --out " + (dir / "none") + " --resume");
  CHECK(resume.exit_code == 1);
}
