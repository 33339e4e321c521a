#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "run_command.h"

using fsd::test::countLines;
using fsd::test::exampleWorld;
using fsd::test::runFsdvln;

namespace {
// A file in a folder of this test run's own.
std::string writeTemp(const std::string& name, const std::string& text) {
  static const fsd::test::TempDir dir("world-info");
  const std::string path = dir / name;
  std::ofstream(path) << text;
  return path;
}
}  // namespace

TEST_CASE("world info summarises the shipped example", "[cli]") {
  const auto r = runFsdvln("world info " + exampleWorld("demo"));
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.empty());
  CHECK(r.out.find("buildings  21") != std::string::npos);
  CHECK(r.out.find("pagoda     2") != std::string::npos);
  CHECK(r.out.find("the grey pagoda-shaped building with louvered windows") != std::string::npos);
}

TEST_CASE("world info --json gives counts per shape, bounds and landmarks", "[cli]") {
  const auto r = runFsdvln("world info --json " + exampleWorld("demo"));
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["schema"] == "fsdvln.world_info/1");
  CHECK(j["buildings"] == 21);
  for (const char* shape :
       {"box", "cylinder", "tiered", "pagoda", "lshape", "dome", "house", "tree"}) {
    CHECK(j["shapes"][shape].get<int>() >= 2);
  }
  CHECK(j["bounds"]["default"] == true);
  CHECK(j["landmarks"].size() == 8);
  CHECK(j["landmarks"][0]["description"].is_string());
}

TEST_CASE("a bad world file: one line on stderr naming the field, non-zero exit", "[cli]") {
  const auto path = writeTemp(
      "fsdvln-bad-world.json",
      R"({"schema": "fsdvln.world/1", "buildings": [{"id": "a", "shape": "box", "center": [0, 0],
          "size": [10, -1], "height": 3}]})");
  const auto r = runFsdvln("world info " + path);
  CHECK(r.exit_code != 0);
  CHECK(r.out.empty());
  CHECK(countLines(r.err) == 1);
  CHECK(r.err == "fsdvln: error: " + path +
                     ": /buildings/0/size/1: expected a size from 0 to 2000 metres (exclusive "
                     "of 0), got -1\n");
}

TEST_CASE("a file that is not JSON names line and column", "[cli]") {
  const auto path = writeTemp("fsdvln-not-json.json", "{\n  \"schema\": fsdvln\n}");
  const auto r = runFsdvln("world info " + path);
  CHECK(r.exit_code != 0);
  CHECK(countLines(r.err) == 1);
  CHECK(r.err.rfind("fsdvln: error: " + path + ":2:", 0) == 0);
}

TEST_CASE("unknown fields: the world loads with one warning line each", "[cli]") {
  const auto path = writeTemp(
      "fsdvln-colour.json",
      R"({"schema": "fsdvln.world/1", "buildings": [{"id": "a", "shape": "box", "center": [0, 0],
          "size": [10, 10], "height": 3, "colour": "red"}]})");
  const auto r = runFsdvln("world info " + path);
  CHECK(r.exit_code == 0);
  CHECK(r.err == "fsdvln: warning: " + path + ": /buildings/0/colour: unknown field, kept\n");
}

TEST_CASE("wrong flags and missing files are one-line errors", "[cli]") {
  const auto missing = runFsdvln("world info /nonexistent.json");
  CHECK(missing.exit_code != 0);
  CHECK(countLines(missing.err) == 1);
  const auto flag = runFsdvln("world info --bogus " + exampleWorld("demo"));
  CHECK(flag.exit_code != 0);
  CHECK(countLines(flag.err) == 1);
  CHECK(flag.err.rfind("fsdvln: error: ", 0) == 0);
  const auto none = runFsdvln("");
  CHECK(none.exit_code != 0);
  CHECK(countLines(none.err) == 1);
}

TEST_CASE("every subcommand has --help", "[cli]") {
  for (const char* cmd : {"--help", "world --help", "world info --help"}) {
    const auto r = runFsdvln(cmd);
    CHECK(r.exit_code == 0);
    CHECK(r.out.find("Usage") != std::string::npos);
  }
}
