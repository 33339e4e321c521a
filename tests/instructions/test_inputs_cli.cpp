// Hostile and broken inputs through the command (issue 20): data sets missing their parts,
// budgets, text lengths. Cases that once hung or ran out of memory run under a time limit.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "../core/run_within.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "instructions/dataset.h"
#include "test_world_fixtures.h"

namespace fs = std::filesystem;
using namespace fsd;
using test::countLines;
using test::runFsdvlnWithin;
using test::sourcePath;

namespace {

// Built once through the library (the command's build is tested in tests/tools); copied to break.
const std::string& smallDataset() {
  static const test::TempDir folder("cli-inputs-dataset", false);
  static const std::string dir = [] {
    instructions::DatasetConfig c;
    c.worlds = {test::smallCityFile(worlds::Style::Park),
                test::smallCityFile(worlds::Style::Harbor)};
    c.episodes = 12;
    c.seed = 3;
    c.out = folder.str();
    instructions::buildDataset(c);
    return folder.str();
  }();
  return dir;
}

std::string copyOf(const test::TempDir& folder) {
  fs::copy(smallDataset(), folder.str(), fs::copy_options::recursive);
  return folder.str();
}

void oneLineError(const test::CommandResult& r, const std::string& start) {
  INFO(r.err);
  CHECK((r.exit_code == 1 || r.exit_code == 2));
  CHECK(countLines(r.err) == 1);
  CHECK(r.err.rfind("fsdvln: error: " + start, 0) == 0);
}

// A PNG's height, from its IHDR chunk.
unsigned pngHeight(const std::string& path) {
  const std::string b = readTextFile(path);
  REQUIRE(b.size() > 24);
  unsigned h = 0;
  for (int i = 20; i < 24; ++i) h = h << 8 | static_cast<unsigned char>(b[i]);
  return h;
}

// figure4's episode with another instruction, its world named absolutely.
std::string episodeWithInstruction(const test::TempDir& dir, const std::string& instruction) {
  const std::string source = sourcePath("scenarios/figure4.jsonl");
  std::string line = readTextFile(source);
  line = line.substr(0, line.find('\n'));
  json::Json e = json::parse(line, source);
  e["instruction"] = instruction;
  e["world"] = sourcePath("scenarios/figure4_world.json");
  const std::string file = dir / "episode.jsonl";
  std::ofstream(file) << e.dump() << "\n";
  return file;
}

std::string scenario(const test::TempDir& dir, const std::string& episode_file,
                     const std::string& instruction = "") {
  json::Json s = {{"schema", "fsdvln.scenario/1"},
                  {"episode", {{"file", episode_file}, {"index", 0}}},
                  {"camera", {{"width", 160}, {"height", 120}}}};
  if (!instruction.empty()) s["instruction"] = instruction;
  const std::string file = dir / "scenario.json";
  std::ofstream(file) << s.dump();
  return file;
}

std::string words(std::size_t chars) {
  std::string s;
  while (s.size() < chars) s += "then fly on past the tall red tower ";
  s.resize(chars);
  return s;
}

}  // namespace

TEST_CASE("dataset verify fails on a data set with a split file deleted or emptied",
          "[cli][dataset]") {
  {
    const test::TempDir folder("cli-verify-deleted", false);
    const std::string dir = copyOf(folder);
    fs::remove(dir + "/val_seen.jsonl");
    oneLineError(runFsdvlnWithin(120, "dataset verify " + dir),
                 dir + "/val_seen.jsonl: cannot open: no such file (the manifest's split val_seen");
  }
  {
    const test::TempDir folder("cli-verify-none", false);
    const std::string dir = copyOf(folder);
    for (const char* s : instructions::kSplitNames) fs::remove(dir + "/" + s + ".jsonl");
    oneLineError(runFsdvlnWithin(120, "dataset verify " + dir),
                 dir + "/train.jsonl: cannot open: no such file");
  }
  {
    const test::TempDir folder("cli-verify-empty", false);
    const std::string dir = copyOf(folder);
    std::ofstream(dir + "/train.jsonl", std::ios::trunc).flush();
    oneLineError(runFsdvlnWithin(120, "dataset verify " + dir),
                 dir + "/train.jsonl: expected 10 episodes (");
  }
  // The intact one passes.
  CHECK(runFsdvlnWithin(120, "dataset verify " + smallDataset()).exit_code == 0);
}

TEST_CASE("dataset stats says when the vocabulary or a split is missing", "[cli][dataset]") {
  const test::TempDir folder("cli-stats-missing", false);
  const std::string dir = copyOf(folder);
  fs::remove(dir + "/vocab.json");
  fs::remove(dir + "/val_seen.jsonl");
  const auto r = runFsdvlnWithin(120, "dataset stats " + dir);
  INFO(r.err);
  CHECK(r.exit_code == 0);
  CHECK(r.err ==
        "fsdvln: warning: " + dir +
            "/val_seen.jsonl: missing: the manifest's split val_seen of 1 episode is left out of "
            "the statistics\n"
            "fsdvln: warning: " +
            dir + "/vocab.json: missing: no vocabulary size, token count or <unk> rate\n");
  CHECK(r.out.find("vocabulary: none (no vocab.json)\n") != std::string::npos);
}

TEST_CASE("dataset build over the episode budget is one line naming the limit", "[cli][dataset]") {
  const test::TempDir folder("cli-budget", false);
  const auto r =
      runFsdvlnWithin(60, "dataset build --worlds " + test::smallCityFile(worlds::Style::Park) +
                              " --episodes 1000000000 --quiet --out " + folder.str());
  oneLineError(r, "--episodes: expected at most 200000 episodes");
  CHECK_FALSE(fs::exists(folder.path()));
}

TEST_CASE("dataset build never writes an empty world copy for a world read from a pipe",
          "[cli][dataset]") {
  const test::TempDir folder("cli-pipe-world", false);
  const std::string park = test::smallCityFile(worlds::Style::Park);
  const auto r = runFsdvlnWithin(
      120, "dataset build --worlds /dev/stdin --episodes 3 --quiet --out " + folder.str(),
      "cat '" + park + "'");
  INFO(r.err);
  if (r.exit_code == 0) {
    // Were pipes read, the copy would have to be what was read.
    CHECK(readTextFile(folder / "worlds/stdin") == readTextFile(park));
  } else {
    oneLineError(r, "/dev/stdin: expected a file, got a pipe");
    CHECK_FALSE(fs::exists(folder.path()));
  }
}

TEST_CASE("play refuses an episode whose instruction is over the budget, at once",
          "[cli][play][gl]") {
  const test::TempDir dir("cli-long-instruction");
  const std::string episode = episodeWithInstruction(dir, words(4 << 20));
  const auto r =
      runFsdvlnWithin(120, "play " + scenario(dir, episode) + " --quiet --out " + (dir / "run"));
  oneLineError(r, episode + ":1: /instruction: expected at most 2000 characters, got 4194304");
  CHECK_FALSE(fs::exists(dir / "run"));
}

TEST_CASE("a montage shows a bounded number of title lines, whatever the instruction",
          "[cli][play][gl]") {
  const test::TempDir dir("cli-montage-title");
  const std::string episode = episodeWithInstruction(dir, "Fly to the pagoda.");
  unsigned heights[2] = {0, 0};
  const std::size_t lengths[2] = {1200, 1999};
  for (int i = 0; i < 2; ++i) {
    const std::string out = dir / ("run" + std::to_string(i));
    const auto r = runFsdvlnWithin(
        120, "play " + scenario(dir, episode, words(lengths[i])) + " --quiet --out " + out);
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    heights[i] = pngHeight(out + "/montage.png");
  }
  // Both titles are cut to kMontageTitleLines, so the two montages are the same size.
  CHECK(heights[0] == heights[1]);
  CHECK(heights[1] < 1000);
}
