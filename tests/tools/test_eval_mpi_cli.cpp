// `mpirun -n R fsdvln eval` end to end ([mpi]: listed only in a build with MPI): 1, 2 and 3 ranks
// write the bytes of one process (lockstep and virtual, fsd with frames; run dumps at rank 0),
// one progress bar; a failing episode on one rank fails the job with one line naming the rank
// and the episode, no folder, the journal kept, and the job resumes from it with another rank
// count or without mpirun; checks before any episode fail in one line on every rank alike.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "run_command.h"

using fsd::test::countLines;
using fsd::test::folderFiles;
using fsd::test::runFsdvln;
using fsd::test::runFsdvlnMpi;
using fsd::test::slurp;
namespace fs = std::filesystem;

namespace {

const fs::path& scratch() {
  return fsd::test::demoScratch("eval-mpi");
}
std::string path(const std::string& rel) {
  return (scratch() / rel).string();
}
std::string args(const std::string& data = "ds/train.jsonl", int limit = 9) {
  return "eval --data " + path(data) + " --policy fsd --model " + path("m.safetensors") +
         " --limit " + std::to_string(limit) + " --threads 1 --quiet";
}
std::string journalOf(const std::string& out) {
  const fs::path p(out);
  return (p.parent_path() / ("." + p.filename().string() + ".eval-journal.jsonl")).string();
}
// The files that are the same bytes for the same arguments.
std::map<std::string, std::string> results(const std::string& out) {
  std::map<std::string, std::string> files;
  for (const char* f : {"episodes.jsonl", "summary.json", "summary.md"}) {
    files[f] = slurp(fs::path(out) / f);
  }
  return files;
}
// The lines fsdvln wrote as errors (mpirun adds its own notes around them).
std::string errorLines(const std::string& err) {
  std::istringstream in(err);
  std::string out;
  for (std::string line; std::getline(in, line);) {
    if (line.find("fsdvln: error: ") != std::string::npos) out += line + "\n";
  }
  return out;
}
// Nothing of an evaluation into `out` but its journal: no folder, no staging folder.
void checkNoFolder(const std::string& out) {
  CHECK_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(fs::path(out).parent_path())) {
    const std::string name = e.path().filename().string();
    CHECK(name.find("." + fs::path(out).filename().string() + ".partial") == std::string::npos);
  }
}

// Plain, then 1, 2 and 3 ranks: the same files and the same report.
void checkRanks(const std::string& mode, const std::string& name) {
  const std::string plain = path(name + "-plain");
  const auto p = runFsdvln(args() + mode + " --out " + plain);
  INFO(p.err);
  REQUIRE(p.exit_code == 0);
  const std::string figures = p.out.substr(0, p.out.find("; results in "));
  for (int ranks = 1; ranks <= 3; ++ranks) {
    const std::string out = path(name + "-" + std::to_string(ranks));
    const auto r = runFsdvlnMpi(ranks, args() + mode + " --out " + out);
    INFO(ranks << " ranks: " << r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(r.out == figures + "; results in " + out + "\n");
    CHECK(errorLines(r.err).empty());
    CHECK(results(out) == results(plain));
    CHECK(countLines(slurp(out + "/timing.jsonl")) == 9);
    CHECK_FALSE(fs::exists(journalOf(out)));
  }
}

}  // namespace

TEST_CASE("eval under mpirun: 1, 2 and 3 ranks write the bytes of one process, lockstep",
          "[mpi][cli][eval]") {
  checkRanks("", "lock");
}

TEST_CASE("eval under mpirun: 1, 2 and 3 ranks write the bytes of one process, virtual",
          "[mpi][cli][eval]") {
  checkRanks(" --mode virtual", "virt");
}

TEST_CASE("eval under mpirun: run dumps flown at rank 0, one progress bar", "[mpi][cli][eval]") {
  // Episodes 0 and 1 dumped (rank 0), 2 and 3 on rank 1.
  const std::string dumps = args("ds/train.jsonl", 4) + " --dumps 2";
  const std::string plain = path("dumps-plain"), out = path("dumps-2");
  REQUIRE(runFsdvln(dumps + " --out " + plain).exit_code == 0);
  // Without --quiet: the bar once (rank 0's), ending at the job's total.
  std::string loud = dumps + " --out " + out;
  loud.replace(loud.find(" --quiet"), 8, "");
  const auto r = runFsdvlnMpi(2, loud);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  std::size_t bars = 0;
  for (std::size_t at = r.err.find("] 4/4 100.0 %"); at != std::string::npos;
       at = r.err.find("] 4/4 100.0 %", at + 1)) {
    ++bars;
  }
  CHECK(bars == 1);
  auto deterministic = [](const std::string& folder) {
    auto files = folderFiles(folder);
    for (auto it = files.begin(); it != files.end();) {
      it = fs::path(it->first).filename() == "timing.jsonl" ? files.erase(it) : std::next(it);
    }
    return files;
  };
  CHECK(fs::exists(out + "/dumps/00001/montage.png"));
  CHECK(deterministic(out) == deterministic(plain));
}

TEST_CASE(
    "eval under mpirun: a failing episode names its rank, keeps the journal, and the job "
    "resumes with another rank count",
    "[mpi][cli][eval]") {
  // Episode 5 names a valid world too large for the occupancy tree: its environment fails on
  // the rank that flies it (k % R: rank 2 of 3, rank 1 of 2).
  const std::string worlds = path("ds/worlds");
  std::ofstream(worlds + "/huge.json")
      << R"({"schema": "fsdvln.world/1", "buildings": [)"
      << R"({"id": "sw", "shape": "box", "center": [-15000, -15000], "size": [20, 20], )"
      << R"("height": 40},)"
      << R"({"id": "ne", "shape": "box", "center": [15000, 15000], "size": [20, 20], )"
      << R"("height": 40}]})";
  {
    std::istringstream in(slurp(path("ds/train.jsonl")));
    std::ofstream fail(path("ds/fail.jsonl"));
    int n = 0;
    for (std::string line; std::getline(in, line); ++n) {
      if (n == 5) line.replace(line.find("worlds/demo.json"), 16, "worlds/huge.json");
      fail << line << "\n";
    }
  }
  const std::string out = path("fail");
  const std::string why =
      ": episode 5 (train_000005): octree at 1 m: expected at most 256 M cells in the ray walk's "
      "grid over the buildings' box (its budget, 1.5 GB), got 676 M; use a resolution of at "
      "least 1.39 m, or keep the buildings closer together\n";
  const auto three = runFsdvlnMpi(3, args("ds/fail.jsonl") + " --out " + out);
  CHECK(three.exit_code == 1);
  CHECK(errorLines(three.err) == "fsdvln: error: rank 2 of 3" + why);
  checkNoFolder(out);
  // Rank 0's episodes of the round (0, 3, 6) are in the journal (header first).
  CHECK(countLines(slurp(journalOf(out))) == 4);

  // Continued with 2 ranks: the pending 1, 2, 4, 5, 7, 8 take turns, 5 on rank 1.
  const auto two = runFsdvlnMpi(2, args("ds/fail.jsonl") + " --out " + out);
  CHECK(two.exit_code == 1);
  CHECK(errorLines(two.err) == "fsdvln: error: rank 1 of 2" + why);
  checkNoFolder(out);
  const int journaled = countLines(slurp(journalOf(out))) - 1;
  CHECK(journaled >= 5);

  // The world mended, one process finishes the job: the bytes of an uninterrupted run.
  fs::copy_file(path("ds/worlds/demo.json"), worlds + "/huge.json",
                fs::copy_options::overwrite_existing);
  const auto rest = runFsdvln(args("ds/fail.jsonl") + " --out " + out);
  INFO(rest.err);
  REQUIRE(rest.exit_code == 0);
  CHECK(rest.out.find("(" + std::to_string(journaled) + " from an earlier run)") !=
        std::string::npos);
  const std::string whole = path("fail-whole");
  REQUIRE(runFsdvln(args("ds/fail.jsonl") + " --out " + whole).exit_code == 0);
  CHECK(results(out) == results(whole));
  CHECK_FALSE(fs::exists(journalOf(out)));
}

TEST_CASE("eval under mpirun: checks before any episode fail in one line, nothing written",
          "[mpi][cli][eval]") {
  const std::string out = path("checks");
  struct Case {
    std::string args;
    int code;
    std::string err;
  };
  const std::vector<Case> cases = {
      {"eval --data " + path("none.jsonl") + " --policy oracle --out " + out, 1,
       "rank 0 of 2: " + path("none.jsonl") + ": cannot open: No such file or directory"},
      {args() + " --shard 0/2 --out " + out, 2,
       "--shard: a shard runs as one process, and under mpirun the 2 ranks split the episodes "
       "already: use --shard or mpirun, not both (see --help)"},
      {"eval --data " + path("ds/train.jsonl") + " --policy oracle --threads 0 --out " + out, 2,
       "--threads: expected an integer from 1 to 64, got 0 (see --help)"},
  };
  for (const Case& c : cases) {
    const auto r = runFsdvlnMpi(2, c.args);
    INFO(c.args);
    INFO(r.err);
    CHECK(r.exit_code == c.code);
    CHECK(errorLines(r.err) == "fsdvln: error: " + c.err + "\n");
    CHECK(r.out.empty());
    CHECK_FALSE(fs::exists(out));
    CHECK_FALSE(fs::exists(journalOf(out)));
  }
  // An output folder only rank 0 looks at: refused there, said once.
  const std::string done = path("checks-done");
  REQUIRE(runFsdvln("eval --data " + path("ds/train.jsonl") +
                    " --policy oracle --limit 2 --quiet "
                    "--out " +
                    done)
              .exit_code == 0);
  const auto r = runFsdvlnMpi(3, "eval --data " + path("ds/train.jsonl") +
                                     " --policy oracle --limit 2 --quiet --out " + done);
  CHECK(r.exit_code == 1);
  CHECK(errorLines(r.err) ==
        "fsdvln: error: rank 0 of 3: " + done + ": already exists (use --force to replace it)\n");
}
