// `fsdvln eval --shard I/N` and `fsdvln eval merge` end to end: shards of an fsd evaluation
// (blank frames: no renderer) merged into the bytes of one run, the report lines, both --help
// texts, and bad flags (exit 2) and bad shards (exit 1) that write nothing.
#include <catch2/catch.hpp>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "run_command.h"

using fsd::test::countLines;
using fsd::test::runFsdvln;
using fsd::test::slurp;
namespace fs = std::filesystem;

namespace {

const fs::path& scratch() {
  return fsd::test::demoScratch("eval-shard-cli");
}
std::string path(const std::string& rel) {
  return (scratch() / rel).string();
}
std::string args(int limit = 9) {
  return "eval --data " + path("ds/train.jsonl") + " --policy fsd --model " +
         path("m.safetensors") + " --blank-frames --limit " + std::to_string(limit) + " --quiet";
}
// The files that are the same bytes for the same arguments.
std::map<std::string, std::string> results(const std::string& out) {
  std::map<std::string, std::string> files;
  for (const char* f : {"episodes.jsonl", "summary.json", "summary.md"}) {
    files[f] = slurp(fs::path(out) / f);
  }
  return files;
}

}  // namespace

TEST_CASE("eval --shard I/N and eval merge: the bytes of one run", "[cli][eval]") {
  const std::string whole = path("whole");
  const auto w = runFsdvln(args() + " --out " + whole);
  INFO(w.err);
  REQUIRE(w.exit_code == 0);
  std::vector<std::string> shards;
  for (int i = 0; i < 3; ++i) {
    shards.push_back(path("shard" + std::to_string(i)));
    const auto r = runFsdvln(args() + " --threads " + std::to_string(i + 1) + " --shard " +
                             std::to_string(i) + "/3 --out " + shards.back());
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    CHECK_THAT(r.out,
               Catch::StartsWith("eval: shard " + std::to_string(i) + "/3: 3 of 9 episodes, SR "));
    CHECK_THAT(r.out, Catch::EndsWith("; results in " + shards.back() +
                                      " (fsdvln eval merge puts the shards together)\n"));
    CHECK(countLines(slurp(shards.back() + "/episodes.jsonl")) == 3);
  }
  const std::string out = path("merged");
  const auto m =
      runFsdvln("eval merge " + shards[1] + " " + shards[2] + " " + shards[0] + " --out " + out);
  INFO(m.err);
  REQUIRE(m.exit_code == 0);
  CHECK(m.err.empty());
  CHECK_THAT(m.out, Catch::StartsWith("eval merge: 9 episodes from 3 shards, SR "));
  CHECK_THAT(m.out, Catch::EndsWith("; results in " + out + "\n"));
  // The figures of the one run's line.
  const std::string figures = w.out.substr(w.out.find(", SR "));
  CHECK(m.out.substr(m.out.find(", SR ")).substr(0, figures.find("; results")) ==
        figures.substr(0, figures.find("; results")));
  CHECK(results(out) == results(whole));
  CHECK(countLines(slurp(out + "/timing.jsonl")) == 9);

  // Finished: refused without --force, replaced with it.
  const auto again =
      runFsdvln("eval merge " + shards[0] + " " + shards[1] + " " + shards[2] + " --out " + out);
  CHECK(again.exit_code == 1);
  CHECK(again.err == "fsdvln: error: " + out + ": already exists (use --force to replace it)\n");
  CHECK(runFsdvln("eval merge " + shards[0] + " " + shards[1] + " " + shards[2] + " --out " + out +
                  " --force")
            .exit_code == 0);
}

TEST_CASE("eval --shard and eval merge: --help, bad flags exit 2, bad shards exit 1",
          "[cli][eval]") {
  const auto help = runFsdvln("eval --help");
  CHECK(help.exit_code == 0);
  CHECK(help.out.find("--shard") != std::string::npos);
  CHECK(help.out.find("merge") != std::string::npos);
  const auto mergeHelp = runFsdvln("eval merge --help");
  CHECK(mergeHelp.exit_code == 0);
  CHECK(mergeHelp.out.find("Usage:") != std::string::npos);
  CHECK(mergeHelp.out.find("DIR") != std::string::npos);
  CHECK(mergeHelp.out.find("--policy") == std::string::npos);

  const std::string plain = path("plain");
  REQUIRE(runFsdvln(args(2) + " --out " + plain).exit_code == 0);
  const std::string out = path("bad");
  struct Case {
    std::string args;
    int code;
    std::string err;
  };
  const std::vector<Case> cases = {
      {args() + " --shard 3/3 --out " + out, 2,
       "--shard: expected I/N with 0 <= I < N (shard I of N, counted from 0), got '3/3' (see "
       "--help)"},
      {args() + " --shard 1 --out " + out, 2,
       "--shard: expected I/N with 0 <= I < N (shard I of N, counted from 0), got '1' (see "
       "--help)"},
      {"eval --policy oracle --out " + out, 2, "--data is required (see --help)"},
      {"eval merge --out " + out, 2, "DIR is required (see --help)"},
      {"eval merge " + plain + " " + out, 2, "--out is required (see --help)"},
      {"eval --threads 2 merge " + plain + " --out " + out, 2,
       "--threads: a flag of the evaluation itself; eval merge takes DIR... --out OUT [--force] "
       "(see --help)"},
      {"eval merge " + plain + " --out " + out, 1,
       plain + "/summary.json: /schema: expected \"fsdvln.eval_shard/1\" (the summary of "
               "eval --shard I/N), got \"fsdvln.eval/1\""},
      {"eval merge " + path("nothing") + " --out " + out, 1,
       path("nothing") + "/summary.json: cannot open: No such file or directory"},
  };
  for (const Case& c : cases) {
    const auto r = runFsdvln(c.args);
    INFO(c.args);
    CHECK(r.exit_code == c.code);
    CHECK(r.err == "fsdvln: error: " + c.err + "\n");
    CHECK(r.out.empty());
    CHECK_FALSE(fs::exists(out));
  }
  // A shard missing: named with the shards given.
  const std::string s0 = path("miss0");
  REQUIRE(runFsdvln(args(2) + " --shard 0/2 --out " + s0).exit_code == 0);
  const auto missing = runFsdvln("eval merge " + s0 + " --out " + out);
  CHECK(missing.exit_code == 1);
  CHECK(missing.err == "fsdvln: error: shard 1/2 missing (given: 0/2 in " + s0 + ")\n");
  CHECK_FALSE(fs::exists(out));
}
