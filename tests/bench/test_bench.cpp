// The bench harness and registry: the table's exact layout, the fsdvln.bench/1 document, the
// suites the command offers. Nothing here asserts a speed (DESIGN.md: figures come from
// `fsdvln bench`, never from timed tests).
#include <catch2/catch.hpp>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "bench/bench.h"
#include "bench/suite.h"
#include "core/error.h"
#include "support/support.h"

using namespace fsd::bench;

namespace {

std::vector<BenchResult> fixture() {
  return {{"worlds.generate_ms",
           0.6378123,
           "ms",
           3,
           {param("style", "downtown"), param("seed", 1), param("size", 300.0)}},
          {"sim.a_rather_long_figure_name", 1331234.5, "steps/s", 11, {}},
          {"render.fps",
           2183.0,
           "frames/s",
           100000,
           {param("size", std::vector<long long>{224, 224}), param("frames", 30)}}};
}

}  // namespace

TEST_CASE("The table keeps the layout of the printf table it replaced", "[bench]") {
  // Written with the old format "%-*s %12s  %-9s %7s  %s" (name column as wide as the widest
  // name); scripts that read the table rely on it.
  const std::string expected =
      "name                                median  unit      repeats  params\n"
      "worlds.generate_ms                  0.6378  ms              3  "
      "style=\"downtown\" seed=1 size=300.0\n"
      "sim.a_rather_long_figure_name    1.331e+06  steps/s        11  \n"
      "render.fps                            2183  frames/s   100000  size=[224,224] frames=30\n";
  const std::string text = benchTable(fixture());
  REQUIRE(text.substr(0, expected.size()) == expected);
  const std::string build = text.substr(expected.size());
  CHECK_THAT(build, Catch::Matches("build: (native|portable), .+\n"));
  // No results: just the header, at the narrowest name column.
  CHECK_THAT(benchTable({}), Catch::StartsWith("name       median  unit      repeats  params\n"));
}

TEST_CASE("benchJson writes fsdvln.bench/1 with typed parameters", "[bench]") {
  const std::string text = benchJson(fixture());
  REQUIRE(text.back() == '\n');
  const auto doc = nlohmann::ordered_json::parse(text);
  CHECK(doc["schema"] == "fsdvln.bench/1");
  CHECK(doc["build"]["native"].is_boolean());
  CHECK(doc["build"]["compiler"].is_string());
  REQUIRE(doc["results"].size() == 3);
  const auto& first = doc["results"][0];
  std::vector<std::string> keys;
  for (const auto& [k, v] : first.items()) keys.push_back(k);
  CHECK(keys == std::vector<std::string>{"name", "value", "unit", "repeats", "params"});
  CHECK(first["name"] == "worlds.generate_ms");
  CHECK(first["value"].get<double>() == 0.6378123);
  CHECK(first["unit"] == "ms");
  CHECK(first["repeats"] == 3);
  // Integers stay integers and reals reals, so that 300.0 reads back as it was given.
  CHECK(first["params"].dump() == R"({"style":"downtown","seed":1,"size":300.0})");
  CHECK(doc["results"][1]["params"].dump() == "{}");
  CHECK(doc["results"][2]["params"].dump() == R"({"size":[224,224],"frames":30})");
}

TEST_CASE("The registry offers the six suites in layer order", "[bench]") {
  std::vector<std::string> names;
  for (const Suite& s : suites()) {
    names.push_back(s.name);
    CHECK(!s.help.empty());
    CHECK(s.run != nullptr);
    CHECK(s.takes_world_files == (s.name == "render"));
  }
  CHECK(names ==
        std::vector<std::string>{"worlds", "sim", "render", "nn", "agent", "safety", "python"});
  REQUIRE(findSuite("worlds") != nullptr);
  CHECK(findSuite("worlds")->name == "worlds");
  CHECK(findSuite("eval") == nullptr);
  CHECK_THROWS_AS(registerSuite({99, "nn", "again", findSuite("nn")->run}), std::logic_error);
}

TEST_CASE("The worlds suite gives one figure per style and one for validation", "[bench]") {
  BenchOptions options;
  options.quick = true;
  const auto results = findSuite("worlds")->run(options);
  REQUIRE(results.size() == 6);
  for (std::size_t i = 0; i < 5; ++i) CHECK(results[i].name == "worlds.generate_ms");
  CHECK(results[5].name == "worlds.validate_ms");
  for (const auto& r : results) CHECK(r.repeats == 3);
}

TEST_CASE("The python suite reads Env.step's figures back from the module's interpreter",
          "[bench][gl]") {
  BenchOptions options;
  options.quick = true;
  std::vector<BenchResult> results;
  try {
    results = findSuite("python")->run(options);
  } catch (const fsd::Error& e) {
    // A build without the module says so, and nothing else.
    CHECK(std::string(e.what()) ==
          "bench python: this fsdvln was built without the Python module (configure with "
          "-DFSDVLN_PYTHON=ON; docs/python.md)");
    return;
  }
  REQUIRE(results.size() == 3);
  CHECK(results[0].name == "python.runner_step_ms");
  CHECK(results[1].name == "python.env_step_ms");
  CHECK(results[2].name == "python.env_step_ratio");
  for (const auto& r : results) {
    CHECK(r.value > 0);
    CHECK(r.repeats == 3);
  }
  // The ratio is of the two medians' episodes, so it is near their quotient, not anything.
  CHECK(results[2].value > 0.2);
  CHECK(results[2].value < 5);
}

TEST_CASE("Medians and repeats", "[bench]") {
  CHECK(median({}) == 0);
  CHECK(median({3, 1, 2}) == 2);
  CHECK(median({4, 1, 3, 2}) == 2.5);
  int runs = 0;
  CHECK(timeRepeats(4, [&] { ++runs; }).size() == 4);
  CHECK(runs == 4);
  BenchOptions options;
  CHECK(options.repeatsOr(11) == 11);
  options.quick = true;
  CHECK(options.repeatsOr(11) == 3);
  options.repeats = 5;
  CHECK(options.repeatsOr(11) == 5);
}

TEST_CASE("Bench worlds: the shipped examples, given files, or an error naming the suite",
          "[bench]") {
  const auto quick = exampleBenchWorlds({}, true, "sim");
  REQUIRE(quick.size() == 1);
  CHECK(quick[0].name == "demo");
  const auto given = exampleBenchWorlds({fsd::test::exampleWorld("park")}, true, "render");
  REQUIRE(given.size() == 1);
  CHECK(given[0].name == "park");
  const fsd::test::TempDir empty("bench-no-worlds");
  setenv("FSDVLN_EXAMPLES", empty.str().c_str(), 1);
  try {
    exampleBenchWorlds({}, false, "sim");
    FAIL("no error");
  } catch (const fsd::Error& e) {
    CHECK_THAT(e.what(), Catch::StartsWith("bench sim: no worlds: expected " + empty.str()));
  }
  unsetenv("FSDVLN_EXAMPLES");
}
