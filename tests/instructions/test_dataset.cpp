#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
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

TEST_CASE("dataset build with --force replaces an existing data set, and nothing else",
          "[dataset]") {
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
  // A file called manifest.json is not enough: it must be a data set's.
  std::ofstream(out + "/manifest.json") << "{}";
  CHECK(buildError(c) == out +
                             ": expected a data set folder (with manifest.json of schema "
                             "fsdvln.manifest/1) to replace, got a folder whose manifest.json "
                             "is not one");
  CHECK(fs::exists(out + "/stale.txt"));
  // A data set holding a file a build does not write keeps it, and itself.
  fs::remove(out + "/manifest.json");
  fs::copy(builtDataset(), out, fs::copy_options::recursive);
  CHECK(buildError(c) == out +
                             ": expected a data set folder to replace, got one with stale.txt, "
                             "which a data set folder does not write; --force deletes only what "
                             "the command writes: move it away");
  CHECK(fs::exists(out + "/stale.txt"));
  CHECK(sim::loadEpisodes(out + "/train.jsonl").size() == 32);
  // The figure docs/performance.md draws into the folder is part of it.
  fs::remove(out + "/stale.txt");
  std::ofstream(out + "/stats.png") << "png";
  instructions::buildDataset(c);
  CHECK_FALSE(fs::exists(out + "/stats.png"));
  CHECK(sim::loadEpisodes(out + "/train.jsonl").size() == 10);
}

TEST_CASE("the world copies are the bytes that were loaded", "[dataset]") {
  const fs::path dir = builtDataset();
  CHECK(readTextFile((dir / "worlds/park.json").string()) ==
        readTextFile(test::smallCityFile(worlds::Style::Park)));
  CHECK(readTextFile((dir / "worlds/harbor.json").string()) ==
        readTextFile(test::smallCityFile(worlds::Style::Harbor)));
}

TEST_CASE("a build over the episode budget is refused before any work", "[dataset]") {
  const test::TempDir folder("dataset-budget", false);
  auto c = smallConfig(folder.str());
  // Once a std::bad_alloc: the job list alone took 24 GB.
  c.episodes = 1000000000;
  CHECK(buildError(c) ==
        "--episodes: expected at most 200000 episodes (the largest data set a build holds in "
        "memory and verify reads back), got 1000000000");
  c.episodes = instructions::kMaxDatasetEpisodes + 1;
  CHECK(buildError(c).rfind("--episodes: expected at most 200000 episodes", 0) == 0);
  CHECK_FALSE(fs::exists(folder.path()));
}

namespace {

// A copy of the built data set to break.
std::string copyOfDataset(const test::TempDir& folder) {
  fs::copy(builtDataset(), folder.str(), fs::copy_options::recursive);
  return folder.str();
}

}  // namespace

TEST_CASE("verify checks every split the manifest names, and its count", "[dataset]") {
  {
    const test::TempDir folder("verify-deleted", false);
    const std::string dir = copyOfDataset(folder);
    fs::remove(dir + "/val_seen.jsonl");
    CHECK(verifyError(dir, std::nullopt, 2) ==
          dir +
              "/val_seen.jsonl: cannot open: no such file (the manifest's split val_seen of 4 "
              "episodes)");
    CHECK(verifyError(dir, std::string("val_seen"), 2) ==
          dir +
              "/val_seen.jsonl: cannot open: no such file (the manifest's split val_seen of 4 "
              "episodes)");
    // The others still verify on their own.
    CHECK(instructions::verifyDataset(dir, std::string("train"), 2).at(0).failed == 0);
  }
  {
    const test::TempDir folder("verify-all-deleted", false);
    const std::string dir = copyOfDataset(folder);
    for (const char* s : instructions::kSplitNames) fs::remove(dir + "/" + s + ".jsonl");
    CHECK(verifyError(dir, std::nullopt, 2) ==
          dir +
              "/train.jsonl: cannot open: no such file (the manifest's split train of 32 "
              "episodes)");
  }
  {
    const test::TempDir folder("verify-empty", false);
    const std::string dir = copyOfDataset(folder);
    std::ofstream(dir + "/train.jsonl", std::ios::trunc).flush();
    CHECK(verifyError(dir, std::nullopt, 2) ==
          dir + "/train.jsonl: expected 32 episodes (" + dir +
              "/manifest.json: /splits/train/episodes), got 0");
    auto eps = sim::loadEpisodes(dir + "/val_seen.jsonl");
    eps.pop_back();
    sim::saveEpisodes(eps, dir + "/val_seen.jsonl");
    CHECK(verifyError(dir, std::string("val_seen"), 2) ==
          dir + "/val_seen.jsonl: expected 4 episodes (" + dir +
              "/manifest.json: /splits/val_seen/episodes), got 3");
  }
  {
    // A manifest whose splits are all empty leaves nothing checked: that is no pass.
    const test::TempDir folder("verify-nothing", false);
    const std::string dir = copyOfDataset(folder);
    json::Json manifest = json::parse(readTextFile(dir + "/manifest.json"), dir + "/manifest.json");
    for (const char* s : instructions::kSplitNames) {
      std::ofstream(dir + "/" + s + ".jsonl", std::ios::trunc).flush();
      manifest["splits"][s]["episodes"] = 0;
    }
    writeFileAtomic(dir + "/manifest.json", json::dumpReadable(manifest));
    CHECK(verifyError(dir, std::nullopt, 2) ==
          dir + ": expected episodes to verify, got none (every split checked is empty)");
  }
}

TEST_CASE("stats says what is missing instead of summarising it as nothing", "[dataset]") {
  std::vector<std::string> warnings;
  auto old = setWarningSink([&](const std::string& w) { warnings.push_back(w); });
  const test::TempDir folder("stats-missing", false);
  const std::string dir = copyOfDataset(folder);
  fs::remove(dir + "/vocab.json");
  fs::remove(dir + "/val_unseen.jsonl");
  const auto s = instructions::datasetStatistics(dir);
  setWarningSink(old);
  CHECK(s.episodes == 36);
  CHECK_FALSE(s.has_vocab);
  REQUIRE(warnings.size() == 2);
  CHECK(warnings[0] == dir +
                           "/val_unseen.jsonl: missing: the manifest's split val_unseen of 4 "
                           "episodes is left out of the statistics");
  CHECK(warnings[1] == dir + "/vocab.json: missing: no vocabulary size, token count or <unk> rate");
  const std::string text = instructions::statisticsText(s);
  CHECK(text.find("episodes: 36 (train 32, val_seen 4)\n") == 0);
  CHECK(text.find("vocabulary: none (no vocab.json)\n") != std::string::npos);
  // A built data set says nothing of the kind.
  warnings.clear();
  old = setWarningSink([&](const std::string& w) { warnings.push_back(w); });
  const auto full = instructions::datasetStatistics(builtDataset());
  setWarningSink(old);
  CHECK(warnings.empty());
  CHECK(instructions::statisticsText(full).find("vocabulary: none") == std::string::npos);
}
