// `mpirun -n R fsdvln safety` end to end ([mpi]: listed by CTest only in a build with MPI, label
// mpi): the report folder byte for byte the plain run's for R = 1, 2, 3 (timing.jsonl aside: its
// times are measured), a budget's exit 1 from every rank with the error said once, and a flight
// that fails on one rank named with its rank and episode, no folder written, no hang.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "run_command.h"

using fsd::test::exampleWorld;
using fsd::test::folderFiles;
using fsd::test::runFsdvln;
using fsd::test::runFsdvlnMpi;
using fsd::test::slurp;
using fsd::test::sourcePath;
namespace fs = std::filesystem;

namespace {

// A timing.jsonl (the campaign's, a dump's) without its measured values: the flights or steps
// it lists, in order, with the names of its fields.
std::string withoutTimes(const std::string& text) {
  std::istringstream in(text);
  std::string out;
  for (std::string line; std::getline(in, line);) {
    auto j = nlohmann::json::parse(line);
    for (auto& [key, value] : j.items()) {
      if (key != "family" && key != "index" && key != "shield" && key != "steps" && key != "step")
        value = nullptr;
    }
    out += j.dump() + "\n";
  }
  return out;
}

bool isTiming(const std::string& name) {
  return fs::path(name).filename() == "timing.jsonl";
}

// The campaign `args` as one process (--threads 2) and under mpirun with 1, 2 and 3 ranks
// (--threads 1 each): every file the same bytes, the timing.jsonl files the same lines but for
// their measured times.
void checkSameFolders(const std::string& args) {
  const fsd::test::TempDir dir("safety-mpi");
  const auto plain =
      runFsdvln("safety " + args + " --threads 2 --quiet --out '" + (dir / "p") + "'");
  INFO(plain.err);
  REQUIRE(plain.exit_code == 0);
  const auto files = folderFiles(dir / "p");
  REQUIRE(files.count("timing.jsonl"));
  REQUIRE(files.count("summary.json"));
  for (int ranks : {1, 2, 3}) {
    const std::string out = dir / ("r" + std::to_string(ranks));
    const auto r =
        runFsdvlnMpi(ranks, "safety " + args + " --threads 1 --quiet --out '" + out + "'");
    INFO(ranks << " ranks: " << r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(r.out == plain.out);  // rank 0's lines, once
    auto got = folderFiles(out);
    CHECK(got.size() == files.size());
    for (const auto& [name, bytes] : files) {
      INFO(name);
      REQUIRE(got.count(name) == 1);
      if (isTiming(name)) {
        CHECK(withoutTimes(got[name]) == withoutTimes(bytes));
      } else {
        CHECK(got[name] == bytes);
      }
    }
  }
  // Nothing beside the folders (no rank's staging folder left).
  CHECK(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()) == 4);
}

}  // namespace

TEST_CASE("mpirun safety: random flights with noise and wind, both settings", "[mpi][safety]") {
  // The demo world and a small generated downtown (it has a canyon, demo has none).
  const fsd::test::TempDir dir("safety-mpi-worlds");
  const auto g = runFsdvln("world generate --style downtown --seed 4 --size 300 --out '" +
                           (dir / "downtown.json") + "'");
  REQUIRE(g.exit_code == 0);
  checkSameFolders("--worlds '" + exampleWorld("demo") + "' '" + (dir / "downtown.json") +
                   "' --families canyon,wall_start,graze --episodes 2 --policy random --model '" +
                   sourcePath("models/random.safetensors") +
                   "' --faults 'noise:pos=0.2,yaw=2;wind:speed=0.3,dir=45,gust=0.2' --worst 0");
}

TEST_CASE("mpirun safety: the shipped fsd model with the shield and dropped frames, dumped",
          "[mpi][safety]") {
  // Dumps of the worst flights: flown and written at rank 0, frames and all.
  checkSameFolders("--worlds '" + exampleWorld("demo") +
                   "' --families thin,occluded --episodes 2 --policy fsd --model '" +
                   sourcePath("models/fsd-default.safetensors") +
                   "' --shield on --faults 'noise:pos=0.1;drop:p=0.2' --worst 1");
}

TEST_CASE("mpirun safety: a budget exceeded exits 1 from every rank, said once, report written",
          "[mpi][safety]") {
  const fsd::test::TempDir dir("safety-mpi-budget");
  const auto r = runFsdvlnMpi(
      3, "safety --worlds '" + exampleWorld("demo") +
             "' --families wall_start --episodes 6 --shield off --policy random --model '" +
             sourcePath("models/random.safetensors") +
             "' --max-collision-rate 0 --worst 0 --threads 1 --quiet --out '" + (dir / "s") + "'");
  INFO(r.err);
  CHECK(r.exit_code == 1);
  CHECK(fsd::test::fsdvlnErrorLines(r.err) == 1);
  CHECK(r.err.find("fsdvln: error: safety: 1 budget(s) exceeded, see ") != std::string::npos);
  CHECK(r.out.find("budget exceeded: wall_start (shield off)") != std::string::npos);
  CHECK(slurp(dir / "s/report.md").find("wall_start (shield off): collision rate") !=
        std::string::npos);
}

TEST_CASE("mpirun safety: a flight failing on one rank names the rank and the episode",
          "[mpi][safety]") {
  // A data file whose episode 2 is in a world the simulator cannot hold (sixteen 2 km blocks:
  // more surface than the octree's budget). Worlds of --data files are built when an episode
  // in them flies, so only the rank that flies episode 2 fails: rank 2 of 3 (both settings of an
  // episode on one rank, episodes dealt out in turn).
  const fsd::test::TempDir dir("safety-mpi-fail");
  const fs::path ds = dir.path() / "ds";
  const auto b = runFsdvln("dataset build --worlds '" + exampleWorld("demo") +
                           "' --episodes 10 --seed 3 --quiet --out '" + ds.string() + "'");
  REQUIRE(b.exit_code == 0);
  nlohmann::json slabs = {{"schema", "fsdvln.world/1"}, {"buildings", nlohmann::json::array()}};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      slabs["buildings"].push_back({{"id", "s" + std::to_string(i * 4 + j)},
                                    {"shape", "box"},
                                    {"center", {-6000 + 4000 * i, -6000 + 4000 * j}},
                                    {"size", {1999, 1999}},
                                    {"height", 50}});
  std::ofstream(ds / "worlds/slabs.json") << slabs.dump();
  std::istringstream train(slurp(ds / "train.jsonl"));
  std::string mixed;
  for (int k = 0; k < 4; ++k) {
    std::string line;
    std::getline(train, line);
    auto e = nlohmann::json::parse(line);
    if (k == 2) e["world"] = "worlds/slabs.json";
    mixed += e.dump() + "\n";
  }
  std::ofstream(ds / "mixed.jsonl") << mixed;
  const std::string args = "safety --data '" + (ds / "mixed.jsonl").string() +
                           "' --policy random --model '" + sourcePath("models/random.safetensors") +
                           "' --worst 0 --quiet";
  const std::string why = "mixed episode 2 (shield off): octree at 1 m: expected at most 100 M";

  const auto plain = runFsdvln(args + " --out '" + (dir / "p") + "'");
  CHECK(plain.exit_code == 1);
  CHECK(plain.err.find("fsdvln: error: " + why) == 0);
  CHECK(fsd::test::countLines(plain.err) == 1);
  CHECK_FALSE(fs::exists(dir / "p"));

  const auto r = runFsdvlnMpi(3, args + " --threads 1 --out '" + (dir / "m") + "'", 120);
  INFO(r.err);
  CHECK(r.exit_code == 1);  // not 124: no rank waits for another
  CHECK(r.err.find("fsdvln: error: rank 2 of 3: " + why) != std::string::npos);
  CHECK(fsd::test::fsdvlnErrorLines(r.err) == 1);
  CHECK_FALSE(fs::exists(dir / "m"));
  // Not even a staging folder left beside it.
  CHECK(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()) == 1);
}
