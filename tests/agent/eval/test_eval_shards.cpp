// agent/eval: shards (EvalConfig::shard) and their merge (mergeShards): the merged folder is the
// bytes of one run, whatever the shards' order and thread counts; a shard resumes like a whole
// evaluation; every check of the merge is one line naming the folder and the field, and writes
// nothing; run dumps are carried over ([gl]).
#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "agent/eval/evaluation.h"
#include "agent/eval/merge.h"
#include "core/error.h"
#include "instructions/dataset.h"
#include "support/error_of.h"
#include "support/support.h"

using namespace fsd;
using namespace fsd::agent::eval;
using fsd::test::folderFiles;
using fsd::test::slurp;
using fsd::test::TempDir;
namespace fs = std::filesystem;

namespace {

// A data set of the demo world, built once (under a second).
const std::string& dataset() {
  static const TempDir folder("shard-ds", false);
  static const std::string dir = [] {
    instructions::DatasetConfig c;
    c.worlds = {fsd::test::exampleWorld("demo")};
    c.episodes = 16;
    c.seed = 5;
    c.out = folder.str();
    const auto s = instructions::buildDataset(c);
    REQUIRE(s.counts[0] >= 10);
    return folder.str();
  }();
  return dir;
}

EvalConfig oracle(const std::string& out, std::optional<cluster::Shard> shard = std::nullopt) {
  EvalConfig c;
  c.data = dataset() + "/train.jsonl";
  c.policy = "oracle";
  c.out = out;
  c.threads = 2;
  c.limit = 10;
  c.shard = shard;
  return c;
}

using fsd::test::errorOf;

// Every file but the measured times (timing.jsonl, here and in the run dumps).
std::map<std::string, std::string> deterministicFiles(const std::string& out) {
  auto files = folderFiles(out);
  for (auto it = files.begin(); it != files.end();) {
    it = fs::path(it->first).filename() == "timing.jsonl" ? files.erase(it) : std::next(it);
  }
  return files;
}

MergeConfig merge(std::vector<std::string> shards, const std::string& out) {
  MergeConfig m;
  m.shards = std::move(shards);
  m.out = out;
  return m;
}

void rewrite(const std::string& file, const std::function<void(std::string&)>& edit) {
  std::string text = slurp(file);
  edit(text);
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
}

long long linesIn(const std::string& text) {
  return std::count(text.begin(), text.end(), '\n');
}

void replaceOnce(std::string& text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("shards merged in any order are the bytes of one run", "[eval]") {
  TempDir dir("shards");
  evaluate(oracle(dir / "whole"));
  const auto whole = deterministicFiles(dir / "whole");

  std::vector<std::string> folders;
  for (int i = 0; i < 3; ++i) {
    EvalConfig c = oracle(dir / ("s" + std::to_string(i)), cluster::Shard{i, 3});
    c.threads = 1 + i;  // the thread count changes nothing
    const EvalReport r = evaluate(c);
    CHECK(r.episodes == (i == 0 ? 4 : 3));
    CHECK_THAT(r.summary, Catch::StartsWith("shard " + std::to_string(i) + "/3: " +
                                            std::to_string(r.episodes) + " of 10 episodes, SR "));
    folders.push_back(c.out);
  }
  const auto s1 = nlohmann::json::parse(slurp(dir / "s1/summary.json"));
  CHECK(s1["schema"] == "fsdvln.eval_shard/1");
  CHECK(s1["shard"] == nlohmann::json::parse(R"({"index":1,"count":3})"));
  CHECK(s1["shard_episodes"] == 3);
  CHECK(s1["episodes"] == 10);
  CHECK(s1["data"]["file"] ==
        fs::path(dataset() + "/train.jsonl").lexically_relative(dir.path() / "s1").string());
  CHECK(linesIn(slurp(dir / "s1/episodes.jsonl")) == 3);
  CHECK_FALSE(fs::exists(dir / "s1/summary.md"));

  const EvalReport m = mergeShards(merge({folders[2], folders[0], folders[1]}, dir / "merged"));
  CHECK(m.episodes == 10);
  CHECK(m.aggregate.success_rate == 1.0);
  CHECK_THAT(m.summary, Catch::StartsWith("10 episodes from 3 shards, SR 100.0 % ["));
  CHECK_THAT(m.summary, Catch::EndsWith("; results in " + dir / "merged"));
  CHECK(deterministicFiles(dir / "merged") == whole);
  // timing.jsonl: the shards' own lines, in index order.
  CHECK(linesIn(slurp(dir / "merged/timing.jsonl")) == 10);

  // One shard of one; more shards than episodes (a shard with none).
  evaluate(oracle(dir / "one", cluster::Shard{0, 1}));
  mergeShards(merge({dir / "one"}, dir / "from-one"));
  CHECK(deterministicFiles(dir / "from-one") == whole);
  std::vector<std::string> many;
  for (int i = 0; i < 12; ++i) {
    many.push_back(dir / ("m" + std::to_string(i)));
    const EvalReport r = evaluate(oracle(many.back(), cluster::Shard{i, 12}));
    CHECK(r.episodes == (i < 10 ? 1 : 0));
  }
  CHECK(slurp(dir / "m11/episodes.jsonl").empty());
  mergeShards(merge(many, dir / "from-many"));
  CHECK(deterministicFiles(dir / "from-many") == whole);
}

TEST_CASE("a shard resumes from its journal, and another shard is refused it", "[eval]") {
  TempDir dir("shard-resume");
  EvalConfig c = oracle(dir / "s", cluster::Shard{1, 2});
  evaluate(oracle(dir / "whole", cluster::Shard{1, 2}));
  c.after_journaled = [](long long index) {
    if (index >= 5) throw Error("interrupted");
  };
  CHECK(errorOf([&] { evaluate(c); }) == "interrupted");
  CHECK_FALSE(fs::exists(dir / "s"));
  const std::string journal = journalPath(dir / "s");
  CHECK(slurp(journal).find("\"shard\":\"1/2\"") != std::string::npos);

  EvalConfig other = oracle(dir / "s", cluster::Shard{0, 2});
  CHECK_THAT(errorOf([&] { evaluate(other); }),
             Catch::Contains("an unfinished evaluation with other arguments is there (shard "
                             "\"1/2\" there, \"0/2\" now"));
  c.after_journaled = {};
  const EvalReport r = evaluate(c);
  CHECK(r.resumed >= 1);
  CHECK(deterministicFiles(dir / "s") == deterministicFiles(dir / "whole"));

  // A shard folder is not an evaluation for --force, nor the other way round.
  EvalConfig plain = oracle(dir / "s");
  plain.force = true;
  CHECK_THAT(errorOf([&] { evaluate(plain); }), Catch::Contains("expected an evaluation"));
  EvalConfig again = oracle(dir / "s", cluster::Shard{1, 2});
  CHECK(errorOf([&] { evaluate(again); }) ==
        dir / "s" + ": already exists (use --force to replace it)");
  again.force = true;
  CHECK(evaluate(again).episodes == 5);
}

TEST_CASE("merge: every check is one line naming the folder and the field, and writes nothing",
          "[eval]") {
  TempDir dir("merge-checks");
  const std::string a = dir / "a", b = dir / "b", c = dir / "c", out = dir / "out";
  for (int i = 0; i < 3; ++i)
    evaluate(oracle(dir / std::string(1, char('a' + i)), cluster::Shard{i, 3}));
  evaluate(oracle(dir / "plain"));

  // Shards of other evaluations: each field that changes a result or the summary.
  auto shardWith = [&](const std::string& name, int index, int count,
                       const std::function<void(EvalConfig&)>& change) {
    EvalConfig e = oracle(dir / name, cluster::Shard{index, count});
    change(e);
    evaluate(e);
    return dir / name;
  };
  const std::string seed9 = shardWith("seed9", 1, 3, [](EvalConfig& e) { e.seed = 9; });
  const std::string limit9 = shardWith("limit9", 1, 3, [](EvalConfig& e) { e.limit = 9; });
  const std::string aerial = shardWith(
      "aerial", 1, 3, [](EvalConfig& e) { e.convention = sim::MetricConvention::AerialVln; });
  const std::string half = shardWith("half", 1, 2, [](EvalConfig&) {});
  const std::string blank = shardWith("blank", 1, 3, [](EvalConfig& e) { e.blank_frames = true; });
  // Another data set: the same one with its first episode again at the end.
  fs::copy(dataset(), dir / "ds2", fs::copy_options::recursive);
  rewrite(dir / "ds2/train.jsonl", [](std::string& t) { t += t.substr(0, t.find('\n') + 1); });
  const std::string data =
      shardWith("data", 1, 3, [&](EvalConfig& e) { e.data = dir / "ds2/train.jsonl"; });

  const std::string tail = ": not a shard of the same evaluation";
  struct Case {
    std::vector<std::string> shards;
    std::string error;
  };
  const std::vector<Case> cases = {
      {{}, "merge: expected at least one shard folder, got none"},
      {{a, dir / "nothing", c},
       dir / "nothing/summary.json: cannot open: No such file or directory"},
      {{a, dir / "plain", c},
       dir / "plain/summary.json: /schema: expected \"fsdvln.eval_shard/1\" (the summary of eval "
             "--shard I/N), got \"fsdvln.eval/1\""},
      {{a, seed9, c},
       seed9 + "/summary.json: /seed: expected 0 (as in " + a + "/summary.json), got 9" + tail},
      {{a, limit9, c},
       limit9 + "/summary.json: /episodes: expected 10 (as in " + a + "/summary.json), got 9" +
           tail},
      {{a, aerial, c},
       aerial + "/summary.json: /convention: expected \"textbook\" (as in " + a +
           "/summary.json), got \"aerialvln\"" + tail},
      {{a, half, c},
       half + "/summary.json: /shard/count: expected 3 (as in " + a + "/summary.json), got 2" +
           tail},
      {{a, blank, c},
       blank + "/summary.json: /blank_frames: expected false (as in " + a +
           "/summary.json), got true" + tail},
      {{a, b, c, b}, b + ": shard 1/3 given twice (also " + b + ")"},
      {{c, a}, "shard 1/3 missing (given: 0/3 in " + a + ", 2/3 in " + c + ")"},
  };
  for (const Case& k : cases) {
    INFO(k.error);
    CHECK(errorOf([&] { mergeShards(merge(k.shards, out)); }) == k.error);
    CHECK_FALSE(fs::exists(out));
  }
  // The data set's bytes (its hash) come first of the data's fields.
  const std::string dataError = errorOf([&] { mergeShards(merge({a, data, c}, out)); });
  CHECK_THAT(dataError, Catch::StartsWith(data + "/summary.json: /data/sha256: expected \""));
  CHECK_THAT(dataError, Catch::EndsWith(tail));

  // A shard's files must hold exactly its episodes: lines missing, out of order, malformed.
  auto broken = [&](const std::string& name, const std::string& file,
                    const std::function<void(std::string&)>& edit) {
    fs::copy(b, dir / name, fs::copy_options::recursive);
    rewrite(dir / name + "/" + file, edit);
    return dir / name;
  };
  const std::string shortB = broken(
      "short", "episodes.jsonl", [](std::string& t) { t.resize(t.rfind('\n', t.size() - 2) + 1); });
  const std::string swapped = broken("swapped", "episodes.jsonl", [](std::string& t) {
    replaceOnce(t, "{\"index\":4,", "{\"index\":7,");
  });
  const std::string badLine = broken(
      "badline", "timing.jsonl", [](std::string& t) { replaceOnce(t, "{\"index\":4,", "{index"); });
  const std::string shortTiming = broken("shorttiming", "timing.jsonl", [](std::string& t) {
    t.resize(t.rfind('\n', t.size() - 2) + 1);
  });
  const std::string count = broken("count", "summary.json", [](std::string& t) {
    replaceOnce(t, "\"shard_episodes\": 3", "\"shard_episodes\": 4");
  });
  const std::string noMetrics = broken("nometrics", "episodes.jsonl", [](std::string& t) {
    replaceOnce(t, "\"metrics\":", "\"metricz\":");
  });
  const std::string words = "the episodes i < 10 with i % 3 == 1";
  const std::vector<Case> files = {
      {{a, shortB, c}, shortB + "/episodes.jsonl: expected 3 lines (" + words + "), got 2"},
      {{a, swapped, c},
       swapped + "/episodes.jsonl:2: /index: expected 4 (" + words + ", in order), got 7"},
      {{a, shortTiming, c}, shortTiming + "/timing.jsonl: expected 3 lines (" + words + "), got 2"},
      {{a, count, c}, count + "/summary.json: /shard_episodes: expected 3 (" + words + "), got 4"},
      {{a, noMetrics, c},
       noMetrics + "/episodes.jsonl:1: /metrics: expected an object, got nothing (the field is "
                   "missing)"},
  };
  for (const Case& k : files) {
    INFO(k.error);
    CHECK(errorOf([&] { mergeShards(merge(k.shards, out)); }) == k.error);
    CHECK_FALSE(fs::exists(out));
  }
  CHECK_THAT(errorOf([&] {
               mergeShards(merge({a, badLine, c}, out));
             }),
             Catch::StartsWith(badLine + "/timing.jsonl:2:"));

  // The output folder: the one --force rule of an evaluation.
  mergeShards(merge({a, b, c}, out));
  CHECK(errorOf([&] {
          mergeShards(merge({a, b, c}, out));
        }) == out + ": already exists (use --force to replace it)");
  MergeConfig forced = merge({a, b, c}, out);
  forced.force = true;
  CHECK(mergeShards(forced).episodes == 10);
  MergeConfig onto = merge({a, b, c}, a);
  onto.force = true;
  CHECK_THAT(errorOf([&] { mergeShards(onto); }), Catch::Contains("expected an evaluation"));
  CHECK(fs::exists(a + "/summary.json"));
}

TEST_CASE("shards with run dumps: merge carries them over, the folder of one run", "[gl][eval]") {
  TempDir dir("shard-dumps");
  EvalConfig whole = oracle(dir / "whole");
  whole.limit = 5;
  whole.dumps = 3;
  evaluate(whole);
  std::vector<std::string> shards;
  for (int i = 0; i < 2; ++i) {
    EvalConfig s = whole;
    s.out = dir / ("s" + std::to_string(i));
    s.shard = cluster::Shard{i, 2};
    evaluate(s);
    shards.push_back(s.out);
  }
  CHECK(fs::is_directory(dir / "s0/dumps/00002"));
  CHECK(fs::is_directory(dir / "s1/dumps/00001"));
  CHECK_FALSE(fs::exists(dir / "s1/dumps/00003"));
  mergeShards(merge(shards, dir / "merged"));
  CHECK(deterministicFiles(dir / "merged") == deterministicFiles(dir / "whole"));
  CHECK(fs::exists(dir / "merged/dumps/00001/montage.png"));

  // A shard without the dump its summary promises.
  fs::remove_all(dir / "s1/dumps/00001");
  CHECK(errorOf([&] { mergeShards(merge(shards, dir / "m2")); }) ==
        dir / "s1/dumps/00001" + ": expected the run dump of episode 1 (" + dir / "s1" +
            "/summary.json says the first 3 episodes have one), got nothing");
  CHECK_FALSE(fs::exists(dir / "m2"));
}
