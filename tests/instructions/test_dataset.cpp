#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "instructions/dataset.h"
#include "instructions/tokenizer.h"
#include "sim/episode.h"
#include "test_world_fixtures.h"

using namespace fsd;
namespace fs = std::filesystem;

namespace {

instructions::DatasetConfig smallConfig(const std::string& out) {
  instructions::DatasetConfig c;
  c.worlds = {test::smallCityFile(worlds::Style::Park), test::smallCityFile(worlds::Style::Harbor)};
  c.episodes = 40;
  c.seed = 9;
  c.out = out;
  return c;
}

std::string buildError(const instructions::DatasetConfig& c) {
  try {
    instructions::buildDataset(c);
  } catch (const Error& e) {
    return e.what();
  }
  return "accepted";
}

// Built once: the tests below read it.
const std::string& builtDataset() {
  static const test::TempDir folder("dataset", false);
  static const std::string dir = [] {
    instructions::buildDataset(smallConfig(folder.str()));
    return folder.str();
  }();
  return dir;
}

std::string verifyError(const std::string& dir, const std::optional<std::string>& split,
                        int threads) {
  try {
    instructions::verifyDataset(dir, split, threads);
  } catch (const Error& e) {
    return e.what();
  }
  return "accepted";
}

}  // namespace

TEST_CASE("a data set has its splits, vocabulary, manifest and copied worlds", "[dataset]") {
  const fs::path dir = builtDataset();
  for (const char* f : {"train.jsonl", "val_seen.jsonl", "val_unseen.jsonl", "vocab.json",
                        "manifest.json", "worlds/park.json", "worlds/harbor.json"}) {
    CHECK(fs::exists(dir / f));
  }
  const auto train = sim::loadEpisodes((dir / "train.jsonl").string());
  const auto seen = sim::loadEpisodes((dir / "val_seen.jsonl").string());
  const auto unseen = sim::loadEpisodes((dir / "val_unseen.jsonl").string());
  CHECK(train.size() == 32);
  CHECK(seen.size() == 4);
  CHECK(unseen.size() == 4);
  // Episodes name their world relative to their file, inside the data set.
  CHECK(fs::exists(train.front().world_path));
  CHECK(fs::path(train.front().world_path).lexically_normal().string().rfind(dir.string(), 0) == 0);
  const std::string manifest = readTextFile((dir / "manifest.json").string());
  CHECK(manifest.find("\"schema\": \"fsdvln.manifest/1\"") != std::string::npos);
  const auto vocab = instructions::Tokenizer::load((dir / "vocab.json").string());
  CHECK(vocab.size() > 20);
  CHECK(vocab.encode(train.front().instruction).size() > 5);
}

TEST_CASE("the unseen split shares no world with training, and training none with it",
          "[dataset]") {
  const fs::path dir = builtDataset();
  std::set<std::string> train_worlds, unseen_worlds;
  for (const auto& e : sim::loadEpisodes((dir / "train.jsonl").string()))
    train_worlds.insert(e.world);
  for (const auto& e : sim::loadEpisodes((dir / "val_seen.jsonl").string()))
    CHECK(train_worlds.count(e.world));
  for (const auto& e : sim::loadEpisodes((dir / "val_unseen.jsonl").string()))
    unseen_worlds.insert(e.world);
  CHECK(unseen_worlds == std::set<std::string>{"worlds/harbor.json"});
  CHECK(train_worlds == std::set<std::string>{"worlds/park.json"});
}

TEST_CASE("the same command gives the same bytes, whatever the number of threads", "[dataset]") {
  const test::TempDir folder("dataset-1thread", false);
  const std::string other = folder.str();
  auto c = smallConfig(other);
  c.threads = 1;
  instructions::buildDataset(c);
  for (const char* f :
       {"train.jsonl", "val_seen.jsonl", "val_unseen.jsonl", "vocab.json", "manifest.json"}) {
    INFO(f);
    CHECK(readTextFile((fs::path(other) / f).string()) ==
          readTextFile((fs::path(builtDataset()) / f).string()));
  }
}

TEST_CASE("verify replays every reference: SR 100 %, no collision, no mismatch", "[dataset]") {
  const auto report = instructions::verifyDataset(builtDataset(), std::nullopt, 2);
  REQUIRE(report.size() == 3);
  for (const auto& v : report) {
    INFO(v.split);
    CHECK(v.episodes > 0);
    CHECK(v.successes == v.episodes);
    CHECK(v.collisions == 0);
    CHECK(v.mismatches == 0);
    CHECK(v.failed == 0);
  }
}

TEST_CASE("verify catches a reference pose that the replay does not reach", "[dataset]") {
  const test::TempDir folder("dataset-tampered", false);
  const std::string copy = folder.str();
  fs::copy(builtDataset(), copy, fs::copy_options::recursive);
  auto eps = sim::loadEpisodes(copy + "/val_seen.jsonl");
  eps[1].reference_path[3].position.x += 0.01;
  sim::saveEpisodes(eps, copy + "/val_seen.jsonl");
  const auto report = instructions::verifyDataset(copy, std::string("val_seen"), 1);
  REQUIRE(report.size() == 1);
  CHECK(report[0].mismatches == 1);
  CHECK(report[0].failed == 1);
  REQUIRE(report[0].failures.size() == 1);
  CHECK(report[0].failures[0].find(eps[1].episode_id + ": pose 3 is 0.01") == 0);
}

TEST_CASE("verify names the first episode that cannot be replayed, whatever the threads",
          "[dataset]") {
  const test::TempDir folder("dataset-unreplayable", false);
  const std::string copy = folder.str();
  fs::copy(builtDataset(), copy, fs::copy_options::recursive);
  // Episode 0's world fails late (a long file with its error at the end), episode 1's at once
  // (no such file): a pool that reports whichever failure comes first names episode 1.
  std::ostringstream slow;
  slow << R"({"schema": "fsdvln.world/1", "buildings": [)";
  for (int i = 0; i < 20000; ++i) {
    slow << R"({"id": "b)" << i << R"(", "shape": "box", "center": [)" << i % 200 * 3 << ", "
         << i / 200 * 3 << R"(], "size": [1, 1], "height": 5},)";
  }
  slow << R"({"id": "bad", "shape": "box", "center": [0, 0], "size": [1, -1], "height": 5}]})";
  std::ofstream(copy + "/worlds/slow-bad.json") << slow.str();
  auto eps = sim::loadEpisodes(copy + "/val_seen.jsonl");
  eps[0].world = "worlds/slow-bad.json";
  eps[1].world = "worlds/missing.json";
  sim::saveEpisodes(eps, copy + "/val_seen.jsonl");
  for (int threads : {4, 2, 4}) {
    INFO(threads << " threads");
    const std::string message = verifyError(copy, std::string("val_seen"), threads);
    CHECK(message.find("slow-bad.json: /buildings/20000/size/1: expected") != std::string::npos);
  }
  // Over all splits, the first failing split is the one named.
  CHECK(verifyError(copy, std::nullopt, 3).find("slow-bad.json") != std::string::npos);
}

TEST_CASE("statistics summarise the trajectories like the paper's Figure 3", "[dataset]") {
  const auto s = instructions::datasetStatistics(builtDataset());
  CHECK(s.episodes == 40);
  CHECK(s.within_50_150 == Approx(1.0));
  CHECK(s.with_turn >= 0.7);
  CHECK(s.vocab_size > 20);
  long long total = 0;
  for (long long c : s.path_length_m.counts) total += c;
  CHECK(total == 40);
  const test::TempDir folder("stats");
  const std::string png = folder / "stats.png";
  instructions::writeStatisticsPng(s, png);
  const std::string bytes = readTextFile(png);
  CHECK(bytes.substr(1, 3) == "PNG");
}

TEST_CASE("bad inputs get one-line errors and leave nothing behind", "[dataset]") {
  const test::TempDir folder("dataset-bad", false);
  const std::string out = folder.str();
  auto c = smallConfig(out);
  c.worlds = {"/nonexistent/city.json"};
  CHECK(buildError(c).find("/nonexistent/city.json: cannot open") == 0);
  c = smallConfig(out);
  c.worlds = {test::smallCityFile(worlds::Style::Harbor)};
  CHECK(buildError(c) ==
        "--worlds: every world has the unseen style harbor: none is left for training");
  c = smallConfig(out);
  c.episodes = 0;
  CHECK(buildError(c) == "--episodes: expected a positive count, got 0");
  c = smallConfig(builtDataset());
  CHECK(buildError(c) == builtDataset() + ": already exists (use --force to replace it)");
  CHECK_FALSE(fs::exists(out));
  for (const std::string& e : {buildError(c)}) CHECK(e.find('\n') == std::string::npos);
  CHECK(verifyError(out, std::nullopt, 1) ==
        out + ": expected a data set folder, got no such folder");
  CHECK(verifyError(builtDataset(), std::string("test"), 1) ==
        "--split: expected one of train, val_seen, val_unseen, got \"test\"");
}

TEST_CASE("dataset build with --force replaces an existing data set", "[dataset]") {
  const test::TempDir folder("dataset-force");
  const std::string out = folder.str();
  std::ofstream(out + "/stale.txt") << "old";
  auto c = smallConfig(out);
  c.episodes = 12;
  c.force = true;
  // A folder that is not a data set is never replaced, --force or not.
  CHECK(buildError(c) == out +
                             ": expected a data set folder (with manifest.json) to replace, got "
                             "a folder that is not one");
  CHECK(fs::exists(out + "/stale.txt"));
  std::ofstream(out + "/manifest.json") << "{}";
  instructions::buildDataset(c);
  CHECK_FALSE(fs::exists(out + "/stale.txt"));
  CHECK(sim::loadEpisodes(out + "/train.jsonl").size() == 10);
}
