// agent/eval: the Wilson interval against hand-computed values, oracle evaluation of a small data
// set, the same bytes for any thread count and after an interrupted run, the output folder and
// journal rules, bad inputs that write nothing, and blank frames.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "agent/baselines/baseline_model.h"
#include "agent/eval/blank_frames.h"
#include "agent/eval/evaluation.h"
#include "agent/eval/results_tables.h"
#include "agent/model/fsd_model.h"
#include "agent/runtime/episode_runner.h"
#include "core/error.h"
#include "core/sha256.h"
#include "instructions/dataset.h"
#include "instructions/tokenizer.h"
#include "sim/episode.h"
#include "support/error_of.h"
#include "support/support.h"
#include "worlds/world_json.h"

using namespace fsd;
using namespace fsd::agent;
using namespace fsd::agent::eval;
using fsd::test::exampleWorld;
using fsd::test::folderFiles;
using fsd::test::slurp;
using fsd::test::sourcePath;
using fsd::test::TempDir;
namespace fs = std::filesystem;

namespace {

// A data set of two worlds (so that a worker holds two environments), built once: the demo
// world and the Figure 4 world, 24 episodes (under a second).
const std::string& dataset() {
  static const TempDir folder("eval-ds", false);
  static const std::string dir = [] {
    instructions::DatasetConfig c;
    c.worlds = {exampleWorld("demo"), sourcePath("scenarios/figure4_world.json")};
    c.episodes = 24;
    c.seed = 5;
    c.out = folder.str();
    const auto s = instructions::buildDataset(c);
    REQUIRE(s.counts[0] >= 12);
    return folder.str();
  }();
  return dir;
}
std::string train() {
  return dataset() + "/train.jsonl";
}

// An untrained model for the data set's vocabulary, written once.
const std::string& modelFile() {
  static const TempDir folder("eval-model");
  static const std::string path = [] {
    const std::string p = folder / "m.safetensors";
    model::FsdModel::initialized({}, instructions::Tokenizer::load(dataset() + "/vocab.json"), 2)
        .save(p);
    return p;
  }();
  return path;
}

EvalConfig oracleConfig(const std::string& out) {
  EvalConfig c;
  c.data = train();
  c.policy = "oracle";
  c.out = out;
  c.threads = 2;
  return c;
}

nlohmann::json summaryOf(const std::string& out) {
  return nlohmann::json::parse(slurp(out + "/summary.json"));
}

std::vector<nlohmann::json> linesOf(const std::string& file) {
  std::vector<nlohmann::json> out;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) out.push_back(nlohmann::json::parse(line));
  return out;
}

using fsd::test::errorOf;

// Everything but timing.jsonl, the one file that holds measured times.
std::map<std::string, std::string> deterministicFiles(const std::string& out) {
  auto files = folderFiles(out);
  REQUIRE(files.count("timing.jsonl"));
  files.erase("timing.jsonl");
  return files;
}

// Nothing of an evaluation into `out`: no folder, no journal, no staging folder beside it.
void checkNothingWritten(const std::string& out) {
  CHECK_FALSE(fs::exists(out));
  CHECK_FALSE(fs::exists(journalPath(out)));
  for (const auto& e : fs::directory_iterator(fs::path(out).parent_path())) {
    CHECK(e.path().filename().string().find(fs::path(out).filename().string()) ==
          std::string::npos);
  }
}

// Remembers what it was shown; plays forward_3 then stop.
class FrameRecorder : public Policy {
 public:
  std::optional<worlds::CameraConfig> own;
  std::vector<cv::Mat> frames;
  std::string name() const override { return "recorder"; }
  bool needsFrames() const override { return true; }
  std::optional<worlds::CameraConfig> camera() const override { return own; }
  void reset(const PolicyContext&) override {}
  std::optional<sim::Action> act(const Observation& o) override {
    frames.push_back(o.rgb ? o.rgb->clone() : cv::Mat());
    return frames.size() < 3 ? sim::Action::Forward3 : sim::Action::Stop;
  }
};

}  // namespace

TEST_CASE("the Wilson interval matches values computed by hand", "[eval]") {
  // z = 1.959964, z^2/n = 0.384146 at n = 10; by hand: 0/10 -> [0, 0.384146 / 1.384146],
  // 10/10 -> [1 / 1.384146, 1], 5/10 -> 0.5 -/+ 1.416015 * sqrt(0.025 + 0.009604).
  const Interval none = wilsonInterval(0, 10), all = wilsonInterval(10, 10),
                 half = wilsonInterval(5, 10);
  CHECK(none.low == 0);
  CHECK(none.high == Approx(0.2775328).margin(1e-6));
  CHECK(all.low == Approx(0.7224672).margin(1e-6));
  CHECK(all.high == 1);
  CHECK(half.low == Approx(0.2365931).margin(1e-6));
  CHECK(half.high == Approx(0.7634069).margin(1e-6));
  CHECK(wilsonInterval(30, 30).low == Approx(0.8864866).margin(1e-6));
  CHECK_THROWS(wilsonInterval(1, 0));
  CHECK_THROWS(wilsonInterval(11, 10));
}

TEST_CASE("oracle evaluation: SR 1, one line per episode in index order, the summary's fields",
          "[eval]") {
  TempDir dir("eval-oracle");
  EvalConfig c = oracleConfig(dir / "out");
  c.limit = 12;
  std::vector<EvalProgress> seen;
  const EvalReport report = evaluate(c, [&](const EvalProgress& p) { seen.push_back(p); });
  CHECK(report.episodes == 12);
  CHECK(report.resumed == 0);
  CHECK(report.aggregate.success_rate == 1);
  REQUIRE_FALSE(seen.empty());
  CHECK(seen.back().done == 12);
  CHECK(seen.back().successes == 12);

  const auto lines = linesOf(dir / "out/episodes.jsonl");
  const auto all = sim::loadEpisodes(train());
  REQUIRE(lines.size() == 12);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    CHECK(lines[i]["index"] == i);
    CHECK(lines[i]["episode_id"] == all[i].episode_id);
    CHECK(lines[i]["world"] == all[i].world);
    CHECK(lines[i]["reason"] == "stop");
    CHECK(lines[i]["steps"] == all[i].reference_actions.size());
    CHECK(lines[i]["metrics"]["schema"] == "fsdvln.metrics/1");
    CHECK(lines[i]["metrics"]["success"] == true);
  }
  const auto s = summaryOf(dir / "out");
  CHECK(s["schema"] == "fsdvln.eval/1");
  CHECK(s["policy"] == "oracle");
  CHECK(s["model"].is_null());
  CHECK(s["episodes"] == 12);
  CHECK(s["data"]["episodes_in_file"] == all.size());
  CHECK(s["data"]["sha256"] == sha256File(train()));
  // Relative to the summary's folder (DESIGN.md: paths in a file are relative to it).
  CHECK(fs::equivalent(fs::path(dir / "out") / s["data"]["file"].get<std::string>(), train()));
  CHECK(s["metrics"]["success_rate"] == 1.0);
  CHECK(s["metrics"]["episodes"] == 12);
  CHECK(s["success_rate_ci95"]["successes"] == 12);
  CHECK(s["success_rate_ci95"]["low"].get<double>() ==
        Approx(wilsonInterval(12, 12).low).margin(1e-6));
  CHECK(s["success_rate_ci95"]["high"] == 1.0);
  CHECK(s["end_reasons"]["stop"] == 12);
  CHECK(s["end_reasons"]["collision"] == 0);
  CHECK(s["blank_frames"] == false);
  CHECK(s["convention"] == "textbook");
  const std::string md = slurp(dir / "out/summary.md");
  CHECK(md.find("| SR | 100.0 % (95 % Wilson interval ") != std::string::npos);
  CHECK(md.find("textbook") != std::string::npos);
  CHECK(linesOf(dir / "out/timing.jsonl").size() == 12);
  // The journal has served.
  CHECK_FALSE(fs::exists(journalPath(dir / "out")));
}

TEST_CASE("another convention changes the metrics, not the flight", "[eval]") {
  TempDir dir("eval-conv");
  EvalConfig c = oracleConfig(dir / "a");
  c.limit = 4;
  evaluate(c);
  c.out = dir / "b";
  c.convention = sim::MetricConvention::OpenFly;
  evaluate(c);
  const auto a = linesOf(dir / "a/episodes.jsonl"), b = linesOf(dir / "b/episodes.jsonl");
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i]["steps"] == b[i]["steps"]);
    CHECK(b[i]["metrics"]["convention"] == "openfly");
    CHECK(b[i]["metrics"]["ndtw"].is_null());
  }
  CHECK(summaryOf(dir / "b")["convention"] == "openfly");
}

TEST_CASE("the same bytes with 1 and 3 threads", "[eval]") {
  TempDir dir("eval-threads");
  EvalConfig c = oracleConfig(dir / "one");
  c.threads = 1;
  evaluate(c);
  c.out = dir / "three";
  c.threads = 3;
  evaluate(c);
  CHECK(deterministicFiles(dir / "one") == deterministicFiles(dir / "three"));
}

TEST_CASE("an interrupted run continues where it stopped and ends with the same bytes", "[eval]") {
  TempDir dir("eval-resume");
  evaluate(oracleConfig(dir / "whole"));
  const auto whole = deterministicFiles(dir / "whole");

  EvalConfig c = oracleConfig(dir / "out");
  c.threads = 2;
  c.after_journaled = [](long long index) {
    if (index >= 4) throw Error("interrupted");
  };
  CHECK(errorOf([&] { evaluate(c); }) == "interrupted");
  CHECK_FALSE(fs::exists(dir / "out"));
  const std::string journal = journalPath(dir / "out");
  REQUIRE(fs::exists(journal));
  // A kill in the middle of a write: the last line torn.
  std::string text = slurp(journal);
  const long long lines = std::count(text.begin(), text.end(), '\n');
  CHECK(lines >= 1 + 5);
  const std::size_t lastStart = text.rfind('\n', text.size() - 2) + 1;
  text.resize(lastStart + (text.size() - lastStart) / 2);
  std::ofstream(journal, std::ios::binary | std::ios::trunc) << text;

  c.after_journaled = {};
  c.threads = 1;  // another thread count: still the same bytes
  const EvalReport r = evaluate(c);
  CHECK(r.resumed == lines - 2);  // the header and the torn line are not episodes
  CHECK(deterministicFiles(dir / "out") == whole);
  CHECK_FALSE(fs::exists(journal));
}

TEST_CASE("an unfinished run with other arguments is refused, and --force starts it over",
          "[eval]") {
  TempDir dir("eval-args");
  EvalConfig c = oracleConfig(dir / "out");
  c.after_journaled = [](long long index) {
    if (index >= 1) throw Error("interrupted");
  };
  CHECK(errorOf([&] { evaluate(c); }) == "interrupted");
  const std::string journal = journalPath(dir / "out");
  const std::string before = slurp(journal);
  c.after_journaled = {};
  c.seed = 9;
  const std::string msg = errorOf([&] { evaluate(c); });
  CHECK_THAT(msg, Catch::StartsWith(dir / "out" +
                                    ": an unfinished evaluation with other arguments is there "
                                    "(seed 0 there, 9 now, in " +
                                    journal + "): run it again with its arguments"));
  CHECK(slurp(journal) == before);
  CHECK_FALSE(fs::exists(dir / "out"));

  c.force = true;
  CHECK(evaluate(c).resumed == 0);
  CHECK(summaryOf(dir / "out")["seed"] == 9);
}

TEST_CASE("a finished evaluation is replaced only with --force, and only one", "[eval]") {
  TempDir dir("eval-force");
  EvalConfig c = oracleConfig(dir / "out");
  c.limit = 2;
  evaluate(c);
  const std::string first = slurp(dir / "out/summary.json");
  CHECK(errorOf([&] { evaluate(c); }) ==
        dir / "out" + ": already exists (use --force to replace it)");
  c.force = true;
  c.limit = 3;
  evaluate(c);
  CHECK(summaryOf(dir / "out")["episodes"] == 3);
  CHECK(slurp(dir / "out/summary.json") != first);

  // --force never deletes what an evaluation does not write.
  std::ofstream(dir / "out/notes.txt") << "mine";
  CHECK_THAT(errorOf([&] { evaluate(c); }),
             Catch::Contains("got one with notes.txt, which an evaluation does not write"));
  CHECK(fs::exists(dir / "out/notes.txt"));
}

TEST_CASE("bad inputs are one line and write nothing", "[eval]") {
  TempDir dir("eval-bad");
  const std::string out = dir / "out";
  EvalConfig c = oracleConfig(out);

  c.data = dir / "none.jsonl";
  CHECK(errorOf([&] { evaluate(c); }) ==
        dir / "none.jsonl" + ": cannot open: No such file or directory");
  checkNothingWritten(out);

  std::ofstream(dir / "bad.jsonl") << "{\"schema\": \"fsdvln.episode/1\", \"episode_id\": 3}\n";
  c.data = dir / "bad.jsonl";
  CHECK_THAT(errorOf([&] { evaluate(c); }), Catch::StartsWith(dir / "bad.jsonl" + ":1: "));
  checkNothingWritten(out);

  std::ofstream(dir / "empty.jsonl") << "\n";
  c.data = dir / "empty.jsonl";
  CHECK(errorOf([&] { evaluate(c); }) ==
        dir / "empty.jsonl" + ": expected at least one episode, got none");
  checkNothingWritten(out);

  c = oracleConfig(out);
  c.policy = "nope";
  CHECK_THAT(errorOf([&] { evaluate(c); }), Catch::StartsWith("unknown policy 'nope' (valid: "));
  checkNothingWritten(out);

  c.policy = "fsd";
  CHECK(errorOf([&] { evaluate(c); }) == "policy 'fsd' needs a `model` file");
  checkNothingWritten(out);

  // A model made for another vocabulary.
  instructions::Tokenizer other = instructions::Tokenizer::load(dataset() + "/vocab.json");
  const std::string foreign = dir / "foreign.safetensors";
  {
    instructions::DatasetConfig dc;
    dc.worlds = {exampleWorld("demo")};
    dc.episodes = 8;
    dc.seed = 99;
    dc.out = dir / "ds2";
    instructions::buildDataset(dc);
    model::FsdModel::initialized({}, instructions::Tokenizer::load(dir / "ds2/vocab.json"), 1)
        .save(foreign);
  }
  c.model = foreign;
  CHECK_THAT(
      errorOf([&] { evaluate(c); }),
      Catch::StartsWith(foreign + ": vocabulary differs from " + dataset() + "/vocab.json's: "));
  checkNothingWritten(out);

  c = oracleConfig(out);
  c.threads = 0;
  CHECK(errorOf([&] { evaluate(c); }) == "threads: expected at least 1, got 0");
  c = oracleConfig(out);
  c.limit = 0;
  CHECK(errorOf([&] { evaluate(c); }) == "limit: expected at least 1 episode, got 0");
  checkNothingWritten(out);
}

TEST_CASE("a journal line broken in the middle is an error naming it", "[eval]") {
  TempDir dir("eval-corrupt");
  EvalConfig c = oracleConfig(dir / "out");
  c.after_journaled = [](long long index) {
    if (index >= 3) throw Error("interrupted");
  };
  CHECK(errorOf([&] { evaluate(c); }) == "interrupted");
  const std::string journal = journalPath(dir / "out");
  std::string text = slurp(journal);
  const std::size_t second = text.find('\n') + 1;
  text.insert(second, "{\"index\": oops}\n");
  std::ofstream(journal, std::ios::binary | std::ios::trunc) << text;
  c.after_journaled = {};
  CHECK_THAT(errorOf([&] { evaluate(c); }),
             Catch::StartsWith(journal + ":2:") && Catch::EndsWith("(use --force to start over)"));
}

TEST_CASE("blank frames: the policy sees mid-grey at its own size and nothing is rendered",
          "[eval]") {
  const sim::Episode ep = sim::loadEpisode(train(), 0);
  for (bool ownCamera : {false, true}) {
    EnvironmentConfig ec;
    ec.camera.width = 40;
    ec.camera.height = 30;
    Environment env(worlds::loadWorld(ep.world_path), ec);
    auto inner = std::make_unique<FrameRecorder>();
    if (ownCamera) inner->own = worlds::CameraConfig{16, 12};
    FrameRecorder* seen = inner.get();
    BlankFramesPolicy blank(std::move(inner), ec.camera);
    CHECK_FALSE(blank.needsFrames());
    CHECK(blank.name() == "recorder");
    runEpisode(env, blank, sim::resolveEpisode(ep, {}));
    CHECK_FALSE(env.rendererStarted());
    REQUIRE(seen->frames.size() == 3);
    for (const cv::Mat& f : seen->frames) {
      REQUIRE(f.type() == CV_8UC3);
      CHECK(f.cols == (ownCamera ? 16 : 40));
      CHECK(f.rows == (ownCamera ? 12 : 30));
      CHECK(cv::countNonZero(f.reshape(1) != kBlankFrameLevel) == 0);
    }
  }
}

TEST_CASE("fsd: the same bytes with 1 and 2 threads, with frames and with blank frames",
          "[gl][eval]") {
  TempDir dir("eval-fsd");
  EvalConfig c;
  c.data = train();
  c.policy = "fsd";
  c.model = modelFile();
  c.limit = 3;
  c.seed = 4;
  for (bool blank : {false, true}) {
    c.blank_frames = blank;
    c.threads = 1;
    c.out = dir / (std::string(blank ? "blank" : "frames") + "1");
    evaluate(c);
    c.threads = 2;
    c.out = dir / (std::string(blank ? "blank" : "frames") + "2");
    evaluate(c);
  }
  CHECK(deterministicFiles(dir / "frames1") == deterministicFiles(dir / "frames2"));
  CHECK(deterministicFiles(dir / "blank1") == deterministicFiles(dir / "blank2"));
  const auto s = summaryOf(dir / "frames1");
  CHECK(s["model"]["sha256"] == sha256File(modelFile()));
  CHECK(s["seed"] == 4);
  CHECK(summaryOf(dir / "blank1")["blank_frames"] == true);
  // fsd's decisions are timed: timing.jsonl has their total, episodes.jsonl never a time.
  for (const auto& t : linesOf(dir / "frames1/timing.jsonl")) CHECK(t["decision_ms"].is_number());
  CHECK(slurp(dir / "frames1/episodes.jsonl").find("_ms") == std::string::npos);
}

TEST_CASE(
    "eval dumps: the run dumps of the first N episodes, the same results, and a resumed run "
    "flies its journaled ones again for theirs",
    "[eval][gl]") {
  TempDir dir("eval-dumps");
  EvalConfig plain = oracleConfig(dir / "plain");
  plain.limit = 4;
  evaluate(plain);
  EvalConfig c = oracleConfig(dir / "out");
  c.limit = 4;
  c.dumps = 2;
  c.threads = 2;
  c.after_journaled = [](long long index) {
    if (index >= 1) throw Error("interrupted");
  };
  CHECK(errorOf([&] { evaluate(c); }) == "interrupted");
  c.after_journaled = {};
  evaluate(c);
  CHECK(slurp(dir / "out/episodes.jsonl") == slurp(dir / "plain/episodes.jsonl"));
  for (const char* d : {"00000", "00001"}) {
    INFO(d);
    const fs::path dump = fs::path(dir / "out/dumps") / d;
    CHECK(fs::exists(dump / "trajectory.json"));
    CHECK(fs::exists(dump / "montage.png"));
    CHECK(fs::exists(dump / "topdown.png"));
    CHECK(fs::exists(dump / "frames/0000.png"));
    CHECK(fs::exists(dump / "metrics.json"));
  }
  CHECK_FALSE(fs::exists(dir / "out/dumps/00002"));
  CHECK(summaryOf(dir / "out")["dumps"] == 2);
  // --force replaces an evaluation with dumps: they are its files.
  c.force = true;
  c.dumps = 1;
  evaluate(c);
  CHECK(fs::exists(dir / "out/dumps/00000/trajectory.json"));
  CHECK_FALSE(fs::exists(dir / "out/dumps/00001"));
}

namespace {

// Untrained baseline models of every kind for the data set's vocabulary, written once.
std::string baselineFile(baselines::Kind kind) {
  static const TempDir folder("eval-baselines");
  const std::string p = folder / (std::string(baselines::toString(kind)) + ".safetensors");
  if (!fs::exists(p)) {
    baselines::Config c;
    c.kind = kind;
    c.dim = c.hidden = c.head_hidden = 16;
    c.image_size = 32;
    baselines::BaselineModel::initialized(
        c, instructions::Tokenizer::load(dataset() + "/vocab.json"), 3)
        .save(p);
  }
  return p;
}

}  // namespace

TEST_CASE(
    "the baselines fly an evaluation with their model files, the same bytes on 1 and 2 "
    "threads, and refuse another baseline's file",
    "[gl][eval]") {
  TempDir dir("eval-baselines-run");
  for (baselines::Kind k : {baselines::Kind::Random, baselines::Kind::Reactive,
                            baselines::Kind::Seq2Seq, baselines::Kind::Cma}) {
    const std::string name = baselines::toString(k);
    INFO(name);
    EvalConfig c;
    c.data = train();
    c.policy = name;
    c.model = baselineFile(k);
    c.limit = 3;
    c.seed = 2;
    c.threads = 1;
    c.out = dir / (name + "1");
    const EvalReport r = evaluate(c);
    CHECK(r.episodes == 3);
    c.threads = 2;
    c.out = dir / (name + "2");
    evaluate(c);
    CHECK(deterministicFiles(dir / (name + "1")) == deterministicFiles(dir / (name + "2")));
    CHECK(summaryOf(dir / (name + "1"))["policy"] == name);
  }
  EvalConfig wrong;
  wrong.data = train();
  wrong.policy = "cma";
  wrong.model = baselineFile(baselines::Kind::Seq2Seq);
  wrong.out = dir / "wrong";
  CHECK(errorOf([&] { evaluate(wrong); }) ==
        wrong.model + ": a model of policy 'seq2seq', not of 'cma'");
  checkNothingWritten(dir / "wrong");
  wrong.model = modelFile();  // an fsd model for a baseline
  CHECK_THAT(errorOf([&] { evaluate(wrong); }),
             Catch::Contains("expected \"fsdvln.baseline_model/1\""));
  wrong.policy = "fsd";
  wrong.model = baselineFile(baselines::Kind::Cma);  // a baseline's model for fsd
  CHECK_THAT(errorOf([&] { evaluate(wrong); }),
             Catch::Contains("expected \"fsdvln.agent_model/1\""));
}

TEST_CASE("blind is fsd with blank frames: the same flights", "[gl][eval]") {
  TempDir dir("eval-blind");
  EvalConfig c;
  c.data = train();
  c.policy = "fsd";
  c.model = modelFile();
  c.limit = 4;
  c.blank_frames = true;
  c.out = dir / "fsd";
  evaluate(c);
  c.policy = "blind";
  c.blank_frames = false;
  c.out = dir / "blind";
  evaluate(c);
  CHECK(slurp(dir / "fsd/episodes.jsonl") == slurp(dir / "blind/episodes.jsonl"));
}

TEST_CASE(
    "table 1 and table 4: one evaluation per row and split, the header names every input, "
    "the same lockstep numbers twice",
    "[gl][eval]") {
  TempDir dir("eval-tables");
  // The data set as a folder of splits: the test set's train split named val_seen.
  const fs::path data = dir / "data";
  fs::create_directories(data);
  fs::copy_file(train(), data / "val_seen.jsonl");
  fs::copy_file(dataset() + "/vocab.json", data / "vocab.json");
  fs::copy(dataset() + "/worlds", data / "worlds");
  const fs::path models = dir / "models";
  fs::create_directories(models);
  for (baselines::Kind k : {baselines::Kind::Random, baselines::Kind::Reactive,
                            baselines::Kind::Seq2Seq, baselines::Kind::Cma})
    fs::copy_file(baselineFile(k), models / (std::string(baselines::toString(k)) + ".safetensors"));
  fs::copy_file(modelFile(), models / "fsd-default.safetensors");
  ResultsConfig rc;
  rc.data = data.string();
  rc.splits = {"val_seen"};
  rc.models = models.string();
  rc.limit = 3;
  rc.rows = {"random", "seq2seq", "blind", "fsd", "oracle"};
  rc.out = dir / "t1";
  const ResultsReport r = resultsTable(1, rc);
  CHECK_THAT(r.markdown, Catch::Contains(sha256File((data / "val_seen.jsonl").string())));
  CHECK_THAT(r.markdown, Catch::Contains(sha256File(modelFile())));
  CHECK_THAT(r.markdown, Catch::Contains("| oracle (reference) | 100.0 ["));
  CHECK_THAT(r.markdown, Catch::Contains("vs the best baseline"));
  for (const char* row : {"random", "seq2seq", "blind", "fsd", "oracle"})
    CHECK(fs::exists(dir / (std::string("t1/runs/val_seen/") + row + "/summary.json")));
  CHECK_FALSE(fs::exists(dir / "t1/runs/val_seen/cma"));
  const auto csv = slurp(dir / "t1/table1.csv");
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 6);
  // The same command again: the same table, byte for byte.
  rc.out = dir / "t1b";
  resultsTable(1, rc);
  CHECK(slurp(dir / "t1b/table1.csv") == csv);
  // Table 4 needs its H = 2 and H = 4 models: named by --model, or a one-line error first.
  rc.rows = {};
  rc.out = dir / "t4";
  CHECK_THAT(errorOf([&] { resultsTable(4, rc); }),
             Catch::Contains("row h2: model file") && Catch::Contains("fsd-h2.safetensors"));
  CHECK_FALSE(fs::exists(dir / "t4"));
  rc.model = {{"h2", modelFile()}, {"h4", modelFile()}};
  resultsTable(4, rc);
  CHECK(fs::exists(dir / "t4/table4.md"));
  rc.rows = {"nope"};
  CHECK_THAT(errorOf([&] { resultsTable(4, rc); }),
             Catch::Contains("unknown row 'nope'") && Catch::Contains("h1, h2, h4"));
  rc.rows = {};
  rc.model = {};
  rc.splits = {"test"};
  CHECK_THAT(errorOf([&] { resultsTable(1, rc); }), Catch::Contains("no split 'test'"));
}
