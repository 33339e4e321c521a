// `mpirun -n R fsdvln dataset build` end to end ([mpi]: listed by CTest only in a build with MPI,
// label mpi): the data set folder byte for byte the one-process build's for R = 2 and 3, rank 0
// the only one to write and to speak, and an episode that fails on one rank named with its rank
// and index, no folder written, no hang.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "run_command.h"

using fsd::test::exampleWorld;
using fsd::test::folderFiles;
using fsd::test::runFsdvln;
using fsd::test::runFsdvlnMpi;
namespace fs = std::filesystem;

namespace {

// The summary line without the folder's name and the seconds.
std::string withoutTime(const std::string& line, const std::string& folder) {
  if (line.rfind(folder, 0) != 0) return "does not start with " + folder + ": " + line;
  return line.substr(folder.size(), line.rfind(';') - folder.size());
}

}  // namespace

TEST_CASE("mpirun dataset build writes the one-process data set, byte for byte", "[mpi][dataset]") {
  const fsd::test::TempDir dir("dataset-mpi");
  // The demo world and a small generated harbor (the unseen style: val_unseen has episodes).
  const auto g = runFsdvln("world generate --style harbor --seed 4 --size 300 --out '" +
                           (dir / "harbor.json") + "'");
  REQUIRE(g.exit_code == 0);
  const std::string args = "dataset build --worlds '" + exampleWorld("demo") + "' '" +
                           (dir / "harbor.json") + "' --episodes 40 --seed 3";
  fs::create_directories(dir / "runs");
  const auto plain = runFsdvln(args + " --threads 2 --quiet --out '" + (dir / "runs/p") + "'");
  INFO(plain.err);
  REQUIRE(plain.exit_code == 0);
  CHECK(plain.out.find("32 train, 4 val_seen, 4 val_unseen episodes") != std::string::npos);
  const auto files = folderFiles(dir / "runs/p");
  CHECK(files.count("manifest.json") == 1);
  CHECK(files.count("worlds/harbor.json") == 1);
  for (int ranks : {2, 3}) {
    const std::string out = dir / ("runs/r" + std::to_string(ranks));
    const auto r = runFsdvlnMpi(ranks, args + " --threads 1 --out '" + out + "'");
    INFO(ranks << " ranks: " << r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(fsd::test::countLines(r.out) == 1);  // rank 0's summary, once
    CHECK(withoutTime(r.out, out) == withoutTime(plain.out, dir / "runs/p"));
    CHECK(r.err.find("building [") != std::string::npos);  // rank 0's progress bar
    CHECK(folderFiles(out) == files);
  }
  // Nothing beside the three folders: no other rank wrote or staged anything.
  CHECK(std::distance(fs::directory_iterator(dir / "runs"), fs::directory_iterator()) == 3);
}

TEST_CASE("mpirun dataset build: an episode failing on one rank names the rank and the episode",
          "[mpi][dataset]") {
  // A harbor-style world with one shed: no episode can be made in it, and it gets only
  // val_unseen's one episode, the last index (9 of 10): rank 1 of 2 builds it.
  const fsd::test::TempDir dir("dataset-mpi-fail");
  std::ofstream(dir / "pier.json")
      << R"({"schema": "fsdvln.world/1", "name": "pier", "style": "harbor", "buildings": [)"
      << R"({"id": "shed", "shape": "box", "center": [0, 0], "size": [6, 6], "height": 4}]})";
  const std::string args = "dataset build --worlds '" + exampleWorld("demo") + "' '" +
                           (dir / "pier.json") + "' --episodes 10 --seed 3 --quiet";
  const std::string why = "pier.json: no episode found in 40 attempts";

  const auto plain = runFsdvln(args + " --out '" + (dir / "p") + "'");
  CHECK(plain.exit_code == 1);
  CHECK(plain.err.find(why) != std::string::npos);
  CHECK(plain.err.find("rank") == std::string::npos);
  CHECK_FALSE(fs::exists(dir / "p"));

  const auto r = runFsdvlnMpi(2, args + " --threads 1 --out '" + (dir / "m") + "'", 120);
  INFO(r.err);
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("fsdvln: error: rank 1 of 2: episode 9 (val_unseen_000000): ") !=
        std::string::npos);
  CHECK(r.err.find(why) != std::string::npos);
  CHECK(fsd::test::fsdvlnErrorLines(r.err) == 1);
  CHECK_FALSE(fs::exists(dir / "m"));
  // Not even a staging folder left beside it: the world file alone.
  CHECK(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()) == 1);
}
