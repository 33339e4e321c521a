#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "instructions/dataset.h"
#include "instructions/tokenizer.h"
#include "sim/episode.h"
#include "test_world_fixtures.h"
#include "core/error.h"
#include "core/files.h"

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
  static const std::string dir = [] {
    const std::string d = test::tempDir("dataset");
    instructions::buildDataset(smallConfig(d));
    return d;
  }();
  return dir;
}

}  // namespace

TEST_CASE("a data set has its splits, vocabulary, manifest and copied worlds", "[dataset]") {
  const fs::path dir = builtDataset();
  for (const char* f : {"train.jsonl", "val_seen.jsonl", "val_unseen.jsonl", "vocab.json", "manifest.json",
                        "worlds/park.json", "worlds/harbor.json"}) {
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

TEST_CASE("the unseen split shares no world with training, and training none with it", "[dataset]") {
  const fs::path dir = builtDataset();
  std::set<std::string> train_worlds, unseen_worlds;
  for (const auto& e : sim::loadEpisodes((dir / "train.jsonl").string())) train_worlds.insert(e.world);
  for (const auto& e : sim::loadEpisodes((dir / "val_seen.jsonl").string())) CHECK(train_worlds.count(e.world));
  for (const auto& e : sim::loadEpisodes((dir / "val_unseen.jsonl").string())) unseen_worlds.insert(e.world);
  CHECK(unseen_worlds == std::set<std::string>{"worlds/harbor.json"});
  CHECK(train_worlds == std::set<std::string>{"worlds/park.json"});
}

TEST_CASE("the same command gives the same bytes, whatever the number of threads", "[dataset]") {
  const std::string other = test::tempDir("dataset-1thread");
  auto c = smallConfig(other);
  c.threads = 1;
  instructions::buildDataset(c);
  for (const char* f : {"train.jsonl", "val_seen.jsonl", "val_unseen.jsonl", "vocab.json", "manifest.json"}) {
    INFO(f);
    CHECK(readTextFile((fs::path(other) / f).string()) == readTextFile((fs::path(builtDataset()) / f).string()));
  }
  fs::remove_all(other);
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
  const std::string copy = test::tempDir("dataset-tampered");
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
  fs::remove_all(copy);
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
  const std::string png = test::tempDir("stats") + ".png";
  instructions::writeStatisticsPng(s, png);
  const std::string bytes = readTextFile(png);
  CHECK(bytes.substr(1, 3) == "PNG");
  fs::remove(png);
}

TEST_CASE("bad inputs get one-line errors and leave nothing behind", "[dataset]") {
  const std::string out = test::tempDir("dataset-bad");
  auto c = smallConfig(out);
  c.worlds = {"/nonexistent/city.json"};
  CHECK(buildError(c).find("/nonexistent/city.json: cannot open") == 0);
  c = smallConfig(out);
  c.worlds = {test::smallCityFile(worlds::Style::Harbor)};
  CHECK(buildError(c) == "--worlds: every world has the unseen style harbor: none is left for training");
  c = smallConfig(out);
  c.episodes = 0;
  CHECK(buildError(c) == "--episodes: expected a positive count, got 0");
  c = smallConfig(builtDataset());
  CHECK(buildError(c) == builtDataset() + ": already exists (use --force to replace it)");
  CHECK_FALSE(fs::exists(out));
  for (const std::string& e : {buildError(c)}) CHECK(e.find('\n') == std::string::npos);
  try {
    instructions::verifyDataset(out, std::nullopt, 1);
    FAIL("accepted a missing folder");
  } catch (const Error& e) {
    CHECK(std::string(e.what()) == out + ": expected a data set folder, got no such folder");
  }
  try {
    instructions::verifyDataset(builtDataset(), std::string("test"), 1);
    FAIL("accepted a bad split");
  } catch (const Error& e) {
    CHECK(std::string(e.what()) == "--split: expected one of train, val_seen, val_unseen, got \"test\"");
  }
}

TEST_CASE("dataset build with --force replaces an existing data set", "[dataset]") {
  const std::string out = test::tempDir("dataset-force");
  fs::create_directories(out);
  std::ofstream(out + "/stale.txt") << "old";
  auto c = smallConfig(out);
  c.episodes = 12;
  c.force = true;
  // A folder that is not a data set is never replaced, --force or not.
  CHECK(buildError(c) == out + ": expected a data set folder (with manifest.json) to replace, got "
                              "a folder that is not one");
  CHECK(fs::exists(out + "/stale.txt"));
  std::ofstream(out + "/manifest.json") << "{}";
  instructions::buildDataset(c);
  CHECK_FALSE(fs::exists(out + "/stale.txt"));
  CHECK(sim::loadEpisodes(out + "/train.jsonl").size() == 10);
  fs::remove_all(out);
}
