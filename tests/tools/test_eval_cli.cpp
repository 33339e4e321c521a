// `fsdvln eval` end to end: an oracle evaluation of a data set built by the command, its one-line
// report and progress bar, bad flags (exit 2) and bad inputs (exit 1) that write nothing, the
// --force rule, and a run killed with SIGKILL that a second run finishes with the same bytes.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "run_command.h"

using fsd::test::countLines;
using fsd::test::folderFiles;
using fsd::test::runFsdvln;
using fsd::test::slurp;
namespace fs = std::filesystem;

namespace {

// A data set of the demo world (0.3 s) and an untrained model for it, made by the command.
const fs::path& scratch() {
  return fsd::test::demoScratch("eval-cli");
}
std::string path(const std::string& rel) {
  return (scratch() / rel).string();
}
std::string data() {
  return "--data " + path("ds/train.jsonl");
}

// The journal of an evaluation into `out` (agent/eval: a hidden file beside it).
std::string journalOf(const std::string& out) {
  const fs::path p(out);
  return (p.parent_path() / ("." + p.filename().string() + ".eval-journal.jsonl")).string();
}

std::map<std::string, std::string> withoutTiming(const std::string& out) {
  auto files = folderFiles(out);
  files.erase("timing.jsonl");
  return files;
}

}  // namespace

TEST_CASE("eval of the oracle: SR 100 %, the four files, a progress bar", "[cli][eval]") {
  const std::string out = path("oracle");
  const auto r = runFsdvln("eval " + data() + " --policy oracle --threads 2 --out " + out);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(countLines(r.out) == 1);
  CHECK_THAT(r.out, Catch::StartsWith("eval: 18 episodes, SR 100.0 % [82.4 %, 100.0 %], OSR "));
  CHECK_THAT(r.out, Catch::EndsWith("; results in " + out + "\n"));
  CHECK(r.err.find("ep/s") != std::string::npos);
  CHECK(r.err.find("ETA") != std::string::npos);
  CHECK(r.err.find("SR 100.0 %") != std::string::npos);
  for (const char* f : {"episodes.jsonl", "summary.json", "summary.md", "timing.jsonl"}) {
    CHECK(fs::exists(fs::path(out) / f));
  }
  CHECK(countLines(slurp(out + "/episodes.jsonl")) == 18);
  const auto s = nlohmann::json::parse(slurp(out + "/summary.json"));
  CHECK(s["schema"] == "fsdvln.eval/1");
  CHECK(s["data"]["file"] == "../ds/train.jsonl");

  // Finished: refused without --force, replaced with it; --quiet drops the bar.
  const auto again = runFsdvln("eval " + data() + " --policy oracle --out " + out);
  CHECK(again.exit_code == 1);
  CHECK(again.err == "fsdvln: error: " + out + ": already exists (use --force to replace it)\n");
  const auto forced =
      runFsdvln("eval " + data() + " --policy oracle --limit 3 --force --quiet --out " + out);
  CHECK(forced.exit_code == 0);
  CHECK(forced.err.empty());
  CHECK(countLines(slurp(out + "/episodes.jsonl")) == 3);
}

TEST_CASE("eval: bad flags exit 2, bad inputs exit 1, and nothing is written", "[cli][eval]") {
  const std::string out = path("bad");
  struct Case {
    std::string args;
    int code;
    std::string err;
  };
  const std::vector<Case> cases = {
      {data() + " --policy oracle --threads 0", 2, "--threads"},
      {data() + " --policy oracle --limit 0", 2, "--limit"},
      {data() + " --policy nope", 2,
       "--policy: unknown policy 'nope' (valid: blind, cma, fsd, oracle, random, reactive, script, "
       "seq2seq)"},
      {data() + " --policy oracle --metrics vln", 2, "--metrics: unknown metrics convention"},
      {"--data " + path("none.jsonl") + " --policy oracle", 1,
       path("none.jsonl") + ": cannot open: No such file or directory"},
      {data() + " --policy fsd", 1, "policy 'fsd' needs a `model` file"},
      {data() + " --policy fsd --model " + path("ds/vocab.json"), 1, path("ds/vocab.json")},
      {data() + " --policy oracle --mode async", 1,
       "mode: async is the dual-system runtime's, for policy fsd"},
      {data() + " --policy oracle --mode fast", 2, "--mode"},
      {data() + " --policy oracle --dumps -1", 2, "--dumps"},
      {data() + " --policy oracle --mode async --time-scale 0", 2, "--time-scale"},
      {data() + " --policy oracle --mode virtual --slow-ms -1", 2,
       "--slow-ms: expected a number from 0 to 100000, got -1"},
  };
  for (const Case& c : cases) {
    const auto r = runFsdvln("eval " + c.args + " --out " + out);
    INFO(c.args);
    INFO(r.err);
    CHECK(r.exit_code == c.code);
    CHECK(countLines(r.err) == 1);
    CHECK(r.err.find(c.err) != std::string::npos);
    CHECK(r.out.empty());
    CHECK_FALSE(fs::exists(out));
    CHECK_FALSE(fs::exists(journalOf(out)));
  }
  // A malformed episode file names its line.
  std::ofstream(path("bad.jsonl")) << "{\"schema\": \"fsdvln.episode/1\"}\n";
  const auto r = runFsdvln("eval --data " + path("bad.jsonl") + " --policy oracle --out " + out);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::StartsWith("fsdvln: error: " + path("bad.jsonl") + ":1: "));
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("eval killed with SIGKILL continues on the next run and ends with the same bytes",
          "[gl][cli][eval]") {
  auto args = [](int seed, int threads) {
    return "eval " + data() + " --policy fsd --model " + path("m.safetensors") +
           " --limit 6 --quiet --seed " + std::to_string(seed) + " --threads " +
           std::to_string(threads);
  };
  const std::string whole = path("kill-whole"), out = path("kill");
  REQUIRE(runFsdvln(args(2, 2) + " --out " + whole).exit_code == 0);

  std::vector<std::string> words;
  std::istringstream in(args(2, 2) + " --out " + out);
  for (std::string w; in >> w;) words.push_back(w);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::vector<char*> argv;
    const std::string binary = fsd::test::binaryPath();
    argv.push_back(const_cast<char*>(binary.c_str()));
    for (std::string& w : words) argv.push_back(w.data());
    argv.push_back(nullptr);
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    execv(binary.c_str(), argv.data());
    _exit(127);
  }
  // Killed once two episodes are in the journal (the header is its first line).
  const std::string journal = journalOf(out);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (countLines(slurp(journal)) < 3 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  CHECK_FALSE(fs::exists(out));
  const int journaled = countLines(slurp(journal)) - 1;
  CHECK(journaled >= 2);

  // Other arguments are refused, naming the one that differs; the same ones finish it.
  const auto other = runFsdvln(args(3, 2) + " --out " + out);
  CHECK(other.exit_code == 1);
  CHECK(other.err.find("an unfinished evaluation with other arguments is there (seed 2 there, 3 "
                       "now") != std::string::npos);
  const auto rest = runFsdvln(args(2, 1) + " --out " + out);
  INFO(rest.err);
  REQUIRE(rest.exit_code == 0);
  if (journaled < 6) CHECK(rest.out.find("from an earlier run") != std::string::npos);
  CHECK(withoutTiming(out) == withoutTiming(whole));
  CHECK(countLines(slurp(out + "/timing.jsonl")) == 6);
  CHECK_FALSE(fs::exists(journal));
}

TEST_CASE(
    "eval --mode: lockstep is the default, virtual with zero latencies has lockstep's "
    "results, async runs and says so",
    "[cli][eval][gl]") {
  const std::string model = path("m.safetensors");
  const std::string base = data() + " --policy fsd --model " + model + " --limit 3 --quiet";
  const auto d = runFsdvln("eval " + base + " --out " + path("m-default"));
  const auto l = runFsdvln("eval " + base + " --mode lockstep --out " + path("m-lock"));
  const auto v = runFsdvln("eval " + base + " --mode virtual --slow-ms 0 --fast-pass-ms 0 --out " +
                           path("m-virt"));
  const auto a = runFsdvln("eval " + base + " --mode async --threads 1 --out " + path("m-async"));
  INFO(d.err + l.err + v.err + a.err);
  REQUIRE(d.exit_code == 0);
  REQUIRE(l.exit_code == 0);
  REQUIRE(v.exit_code == 0);
  REQUIRE(a.exit_code == 0);
  CHECK(slurp(path("m-default/episodes.jsonl")) == slurp(path("m-lock/episodes.jsonl")));
  // The same flights; only the declared (zero) latencies are in virtual's lines.
  const auto lines = [](const std::string& file) {
    std::vector<nlohmann::json> out;
    std::istringstream in(slurp(file));
    std::string line;
    while (std::getline(in, line)) {
      auto j = nlohmann::json::parse(line);
      j.erase("decision_ms_per_action");
      out.push_back(j);
    }
    return out;
  };
  CHECK(lines(path("m-lock/episodes.jsonl")) == lines(path("m-virt/episodes.jsonl")));
  const auto summary = nlohmann::json::parse(slurp(path("m-async/summary.json")));
  CHECK(summary["mode"]["name"] == "async");
  CHECK(summary["mode"]["time_scale"] == 0.01);
  CHECK(nlohmann::json::parse(slurp(path("m-lock/summary.json")))["mode"]["name"] == "lockstep");
}
