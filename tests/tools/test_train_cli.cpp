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

TEST_CASE("train --model trains a baseline that eval and table 1 then fly [gl]") {
  const fsd::test::TempDir dir("train-baseline-cli");
  REQUIRE(fsd::test::makeDemoDatasetAndModel(dir.path()) == "");
  const std::string ds = dir / "ds";
  const auto s2s = runFsdvln("train --data " + ds +
                             " --model seq2seq --preset tiny --quiet --out " + (dir / "s2s"));
  INFO(s2s.err);
  REQUIRE(s2s.exit_code == 0);
  CHECK(s2s.out.find("s2s/model.safetensors: 60 steps, final loss") != std::string::npos);
  const auto rnd =
      runFsdvln("train --data " + ds + " --model random --quiet --out " + (dir / "rnd"));
  REQUIRE(rnd.exit_code == 0);
  const auto info = runFsdvln("model info " + (dir / "s2s/model.safetensors"));
  CHECK(info.exit_code == 0);
  CHECK(info.out.find("(fsdvln.baseline_model/1)\npolicy         seq2seq\n") != std::string::npos);
  const auto ev =
      runFsdvln("eval --data " + ds + "/val_seen.jsonl --policy seq2seq --model " +
                (dir / "s2s/model.safetensors") + " --limit 2 --quiet --out " + (dir / "ev"));
  INFO(ev.err);
  CHECK(ev.exit_code == 0);
  CHECK(ev.out.find("eval: 2 episodes") != std::string::npos);
  // The config names its baseline; --model must agree with it.
  std::ofstream(dir / "cma.json")
      << R"({"schema": "fsdvln.train_config/1", "preset": "tiny", "baseline": {"policy": "cma"}})";
  const auto clash = runFsdvln("train --data " + ds + " --model seq2seq --config " +
                               (dir / "cma.json") + " --out " + (dir / "clash"));
  CHECK(clash.exit_code == 1);
  CHECK(clash.err.find("the config of cma, not of --model seq2seq") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "clash"));
  const auto init = runFsdvln("train --data " + ds + " --model cma --preset tiny --init " +
                              (dir / "s2s/model.safetensors") + " --out " + (dir / "init"));
  CHECK(init.exit_code == 1);
  CHECK(init.err.find("--init") != std::string::npos);
  // Table 1 of two rows on one split, from the models just made.
  const auto t1 = runFsdvln("table 1 --data " + ds +
                            " --splits val_seen --rows random,seq2seq "
                            "--model random=" +
                            (dir / "rnd/model.safetensors") +
                            " --model seq2seq=" + (dir / "s2s/model.safetensors") +
                            " --limit 2 --quiet --out " + (dir / "t1"));
  INFO(t1.err);
  CHECK(t1.exit_code == 0);
  CHECK(t1.out.find("# Table 1") != std::string::npos);
  CHECK(fs::exists(dir / "t1/table1.csv"));
  const auto bad = runFsdvln("table 1 --data " + ds + " --model seq2seq --out " + (dir / "t1b"));
  CHECK(bad.exit_code == 2);
  CHECK(bad.err.find("--model: expected ROW=FILE") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "t1b"));
}
