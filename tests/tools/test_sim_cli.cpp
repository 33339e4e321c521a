// End-to-end: `fsdvln sim run` and `fsdvln world octomap` on the shipped demo world.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "run_command.h"

using fsd::test::exampleWorld;
using fsd::test::runFsdvln;

TEST_CASE("sim run prints a step record per waypoint, then the summary line", "[sim][cli]") {
  const auto r =
      runFsdvln("sim run --world " + exampleWorld("demo") +
                " --start 0,-40,10,90 --actions forward_9,turn_left,forward_9,stop,forward_3"
                " --goal 0,0,10");
  CHECK(r.exit_code == 0);
  CHECK(r.err.empty());
  CHECK(fsd::test::countLines(r.out) == 6);  // steps 0-4 and the summary
  CHECK(r.out.rfind(
            "{\"step\":0,\"action\":null,\"pose\":{\"position\":[0.0,-40.0,10.0],\"yaw_deg\":90.0}",
            0) == 0);
  CHECK(r.out.find("{\"summary\":{\"steps\":4,\"reason\":\"stop\",\"ignored\":1,") !=
        std::string::npos);
  CHECK(r.out.find("\"metrics\":{\"schema\":\"fsdvln.metrics/1\",\"convention\":\"textbook\"") !=
        std::string::npos);
}

TEST_CASE("sim run: a collision still exits 0, bad input is a one-line error", "[sim][cli]") {
  const std::string world = " --world " + exampleWorld("demo");
  const auto hit =
      runFsdvln("sim run" + world + " --start -25,5,10,90 --actions forward_9,forward_9,stop");
  CHECK(hit.exit_code == 0);
  CHECK(hit.out.find("\"reason\":\"collision\",\"ignored\":1") != std::string::npos);

  const auto bad = runFsdvln("sim run" + world + " --start 0,0,10,0 --actions forward_9,jump");
  CHECK(bad.exit_code == 2);
  CHECK(bad.out.empty());
  CHECK(bad.err.rfind("fsdvln: error: --actions: unknown action 'jump' (valid: stop, forward_3,",
                      0) == 0);
  CHECK(fsd::test::countLines(bad.err) == 1);
  const auto start = runFsdvln("sim run" + world + " --start 0,0,10 --actions stop");
  CHECK(start.err.find("--start: expected x,y,z,yaw_deg") != std::string::npos);
  const auto conv = runFsdvln("sim run" + world + " --start 0,0,10,0 --actions stop --metrics vln");
  CHECK(conv.err.find("unknown metrics convention 'vln'") != std::string::npos);
}

TEST_CASE("sim run --episode takes world, start, goal and reference from the file", "[sim][cli]") {
  namespace fs = std::filesystem;
  const fsd::test::TempDir temp("sim-cli");
  const fs::path dir = temp.path();
  fs::create_directories(dir / "eps");
  fs::copy_file(exampleWorld("demo"), dir / "demo.json");
  std::ofstream(dir / "eps" / "e.jsonl")
      << R"({"schema": "fsdvln.episode/1", "episode_id": "a", "world": "../demo.json",)"
         R"( "instruction": "x", "start": {"position": [0, -40, 10], "yaw_deg": 0},)"
         R"( "goal": {"position": [0, 0, 10]}})"
         "\n"
      << R"({"schema": "fsdvln.episode/1", "episode_id": "b", "world": "../demo.json",)"
         R"( "instruction": "y", "start": {"position": [0, -40, 10], "yaw_deg": 90},)"
         R"( "goal": {"position": [0, -22, 10]}, "reference_path": [[0, -40, 10, 90], [0,)"
         R"( -31, 10, 90], [0, -22, 10, 90]], "reference_actions": ["forward_9",)"
         R"( "forward_9", "stop"]})"
         "\n";
  const auto r = runFsdvln("sim run --episode " + (dir / "eps" / "e.jsonl").string() +
                           " --index 1 --metrics openfly");
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("\"reason\":\"stop\"") != std::string::npos);
  CHECK(r.out.find("\"convention\":\"openfly\",\"ne_m\":0.0,\"success\":true") !=
        std::string::npos);
  const auto missing =
      runFsdvln("sim run --episode " + (dir / "eps" / "e.jsonl").string() + " --index 5");
  CHECK(missing.err.find("expected an episode index from 0 to 1, got 5") != std::string::npos);

  const auto oct = runFsdvln("world octomap --world " + (dir / "demo.json").string() + " --out " +
                             (dir / "demo.bt").string());
  CHECK(oct.exit_code == 0);
  CHECK(fs::file_size(dir / "demo.bt") > 1000);
}
