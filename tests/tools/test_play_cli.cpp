#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "run_command.h"

using fsd::test::countLines;
using fsd::test::folderFiles;
using fsd::test::runFsdvln;
using fsd::test::slurp;
using fsd::test::sourcePath;
namespace fs = std::filesystem;

namespace {
fs::path tempPath(const std::string& name) {
  return fs::temp_directory_path() / ("fsdvln-cli-" + name + "-" + std::to_string(getpid()));
}
}  // namespace

TEST_CASE("play writes a dump and says how the run ended", "[cli][gl]") {
  const fs::path out = tempPath("play");
  fs::remove_all(out);
  const auto r =
      runFsdvln("play " + sourcePath("scenarios/collision.json") + " --out " + out.string());
  REQUIRE(r.exit_code == 0);
  CHECK(countLines(r.out) == 1);
  CHECK(r.out.rfind("play: 4 steps, collision with c01 (the tall red cylindrical tower); dump in ",
                    0) == 0);
  CHECK(fs::exists(out / "trajectory.json"));
  CHECK(fs::exists(out / "frames" / "0004.png"));
  // A second run into the same folder is refused, and leaves the first alone.
  const auto again =
      runFsdvln("play " + sourcePath("scenarios/collision.json") + " --out " + out.string());
  CHECK(again.exit_code == 1);
  CHECK(again.err ==
        "fsdvln: error: " + out.string() + ": already exists (use --force to replace it)\n");
  CHECK(fs::exists(out / "trajectory.json"));
  fs::remove_all(out);
}

TEST_CASE("play: bad scenarios and flags are one-line errors with nothing written", "[cli]") {
  const fs::path out = tempPath("bad");
  fs::remove_all(out);
  const fs::path scenario = tempPath("bad-scenario.json");
  std::ofstream(scenario) << R"({"schema": "fsdvln.scenario/1", "world": "nowhere.json",
      "start": {"position": [0, 0, 10]}, "script": ["forward_9", "fly"]})";
  const auto r = runFsdvln("play " + scenario.string() + " --out " + out.string());
  CHECK(r.exit_code == 1);
  CHECK(countLines(r.err) == 1);
  CHECK(r.err.find(": /script/1: expected one of stop, forward_3") != std::string::npos);
  CHECK_FALSE(fs::exists(out));
  const auto conv = runFsdvln("play " + sourcePath("scenarios/demo.json") + " --out " +
                              out.string() + " --metrics nasa");
  CHECK(conv.exit_code == 2);
  CHECK(countLines(conv.err) == 1);
  CHECK_FALSE(fs::exists(out));
  fs::remove(scenario);
}

TEST_CASE("play: a policy that is not registered is one line naming those that are", "[cli]") {
  const fs::path out = tempPath("policy");
  fs::remove_all(out);
  const fs::path scenario = tempPath("policy-scenario.json");
  const auto withPolicy = [&](const std::string& policy) {
    std::ofstream(scenario) << R"({"schema": "fsdvln.scenario/1", "world": ")" +
                                   sourcePath("worlds/examples/demo.json") +
                                   R"(", "start": {"position": [0, -110, 10]}, "policy": ")" +
                                   policy + "\"}";
  };
  withPolicy("lstm");
  const auto r = runFsdvln("play " + scenario.string() + " --out " + out.string());
  CHECK(r.exit_code == 1);
  CHECK(r.out.empty());
  // fsd registers from a file that nothing else names: the binary keeps it all the same.
  CHECK(r.err ==
        "fsdvln: error: unknown policy 'lstm' (valid: blind, cma, fsd, oracle, random, reactive, "
        "script, seq2seq)\n");
  CHECK_FALSE(fs::exists(out));
  withPolicy("fsd");
  const auto noModel = runFsdvln("play " + scenario.string() + " --out " + out.string());
  CHECK(noModel.exit_code == 1);
  CHECK(noModel.err == "fsdvln: error: policy 'fsd' needs a `model` file\n");
  CHECK_FALSE(fs::exists(out));
  fs::remove(scenario);
}

TEST_CASE("fly reads commands from a pipe and keeps going after a bad one", "[cli]") {
  const fs::path pictures = tempPath("fly");
  const auto r = runFsdvln("fly --world " + sourcePath("worlds/examples/demo.json") +
                               " --start 0,-110,2,90 --out " + pictures.string(),
                           "r\nW\njump\nstatus\nforward_9 now\nquit\n");
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("step 1 ascend: (0.0, -110.0, 5.0)") != std::string::npos);
  CHECK(r.out.find("step 2 forward_9: (0.0, -101.0, 5.0)") != std::string::npos);
  // Errors go to stderr, one line each, and the flight goes on.
  CHECK(r.err ==
        "error: unknown command 'jump' (type help)\n"
        "error: 'forward_9' takes no argument\n");
  CHECK(r.out.find("pose (0.0, -101.0, 5.0)") != std::string::npos);
  CHECK(r.out.find("bye") != std::string::npos);
  const auto bad = runFsdvln(
      "fly --world " + sourcePath("worlds/examples/demo.json") + " --start 0,-110", "quit\n");
  CHECK(bad.exit_code == 2);
  CHECK(bad.err ==
        "fsdvln: error: --start: expected x,y,z,yaw_deg (4 numbers separated by ','), "
        "got '0,-110' (see --help)\n");
  fs::remove_all(pictures);
}

TEST_CASE("world map --episode draws the episode's map, a bad index is one line", "[cli]") {
  const fs::path png = tempPath("episode-map.png");
  const std::string base = "world map --world " + sourcePath("scenarios/figure4_world.json") +
                           " --episode " + sourcePath("scenarios/figure4.jsonl");
  const auto r = runFsdvln(base + " --index 0 --out " + png.string());
  CHECK(r.exit_code == 0);
  CHECK(fs::file_size(png) > 1000);
  fs::remove(png);
  const auto bad = runFsdvln(base + " --index 3 --out " + png.string());
  CHECK(bad.exit_code == 1);
  CHECK(countLines(bad.err) == 1);
  CHECK(bad.err.find("got 3") != std::string::npos);
  CHECK_FALSE(fs::exists(png));
}

TEST_CASE(
    "play --mode async: the dump holds the event log, and a policy without a slow system "
    "refuses a mode",
    "[cli][gl]") {
  const fs::path out = tempPath("play-async");
  fs::remove_all(out);
  const auto r = runFsdvln("play " + sourcePath("scenarios/figure4_fsd.json") +
                           " --mode async --quiet --out " + out.string());
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(fs::exists(out / "events.jsonl"));
  CHECK(fs::exists(out / "timing.jsonl"));
  const std::string events = slurp((out / "events.jsonl").string());
  for (const char* e : {"\"encode\"", "\"publish\"", "\"decide\"", "\"commit\"", "\"depart\""})
    CHECK(events.find(e) != std::string::npos);
  CHECK(slurp((out / "trajectory.json").string()).find("\"hover_s\"") != std::string::npos);
  fs::remove_all(out);
  const auto bad = runFsdvln("play " + sourcePath("scenarios/collision.json") +
                             " --mode lockstep --out " + out.string());
  CHECK(bad.exit_code == 1);
  CHECK(countLines(bad.err) == 1);
  CHECK(bad.err.find("the dual-system runtime flies policy fsd") != std::string::npos);
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("play: Ctrl-C mid-flight joins the runtime's threads and leaves no dump", "[cli][gl]") {
  const fs::path out = tempPath("play-int");
  fs::remove_all(out);
  // At a real UAV's pace the flight takes about a minute: interrupt it after a second.
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const std::string cmd =
        std::string(FSDVLN_BINARY) + " play " + sourcePath("scenarios/figure4_fsd.json") +
        " --mode async --time-scale 1 --quiet --out " + out.string() + " > /dev/null 2>&1";
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Interrupt once the run has begun (its staging folder exists: the handler is in place by
  // then), however long a loaded machine takes to get there, and a second into the flight.
  const auto isStaging = [&] {
    for (const auto& e : fs::directory_iterator(out.parent_path()))
      if (e.path().filename().string().find("." + out.filename().string() + ".partial") !=
          std::string::npos)
        return true;
    return false;
  };
  for (int i = 0; i < 600 && !isStaging(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  kill(pid, SIGINT);
  int status = 0;
  const auto t0 = std::chrono::steady_clock::now();
  waitpid(pid, &status, 0);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CHECK(secs < 5);  // it stopped at once, not after the flight
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);
  CHECK_FALSE(fs::exists(out));
  // Nor a staging folder beside it.
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    CHECK(e.path().filename().string().find("." + out.filename().string() + ".partial") ==
          std::string::npos);
}

TEST_CASE("play --mode lockstep and --mode virtual reproduce their own dumps byte for byte",
          "[cli][gl]") {
  for (const char* mode : {"lockstep", "virtual"}) {
    INFO(mode);
    const fs::path a = tempPath(std::string("rep-a-") + mode),
                   b = tempPath(std::string("rep-b-") + mode);
    for (const fs::path& out : {a, b}) {
      fs::remove_all(out);
      const auto r = runFsdvln("play " + sourcePath("scenarios/figure4_fsd.json") + " --mode " +
                               mode + " --seed 4 --quiet --out " + out.string());
      INFO(r.err);
      REQUIRE(r.exit_code == 0);
    }
    auto fa = folderFiles(a), fb = folderFiles(b);
    REQUIRE(fa.count("timing.jsonl"));  // the measured times, the one file that differs
    fa.erase("timing.jsonl");
    fb.erase("timing.jsonl");
    CHECK(fa.size() > 10);
    CHECK(fa == fb);
    fs::remove_all(a);
    fs::remove_all(b);
  }
}
