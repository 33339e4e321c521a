// `fsdvln bench`: the suites from the registry, their shared flags, and the JSON they print.
#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "tools/run_command.h"

using fsd::test::runFsdvln;

TEST_CASE("bench --help lists every suite, and only render takes --world", "[tools][bench]") {
  const auto help = runFsdvln("bench --help");
  REQUIRE(help.exit_code == 0);
  for (const char* suite : {"worlds", "sim", "render", "nn", "agent"}) {
    CHECK_THAT(help.out, Catch::Contains(std::string("\n  ") + suite + " "));
  }
  for (const char* suite : {"worlds", "sim", "render", "nn", "agent"}) {
    const auto r = runFsdvln(std::string("bench ") + suite + " --help");
    REQUIRE(r.exit_code == 0);
    for (const char* flag : {"--json", "--repeats", "--quick", "--out"}) {
      CHECK_THAT(r.out, Catch::Contains(flag));
    }
    CHECK((r.out.find("--world") != std::string::npos) == (std::string(suite) == "render"));
  }
  CHECK(runFsdvln("bench sim --world x.json").exit_code == 2);
}

TEST_CASE("bench worlds --quick prints fsdvln.bench/1 and --out writes the same",
          "[tools][bench]") {
  // tools/run_command.h and support/support.h do not go together (both define sourcePath), so
  // the output file gets a pid-unique name of its own.
  namespace fs = std::filesystem;
  const fs::path out =
      fs::temp_directory_path() / ("fsdvln-test-bench-cli-" + std::to_string(getpid()) + ".json");
  const auto r = runFsdvln("bench worlds --quick --json --out '" + out.string() + "'");
  const std::string written = fsd::test::slurp(out);
  fs::remove(out);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out == written);
  const auto doc = nlohmann::json::parse(r.out);
  CHECK(doc["schema"] == "fsdvln.bench/1");
  REQUIRE(doc["results"].size() == 6);
  CHECK(doc["results"][0]["params"]["style"] == "downtown");
  const auto table = runFsdvln("bench worlds --quick");
  REQUIRE(table.exit_code == 0);
  CHECK_THAT(table.out, Catch::StartsWith("name                     median  unit      repeats  "
                                          "params\nworlds.generate_ms "));
}

TEST_CASE("bench agent --quick gives every agent figure at both sizes", "[tools][bench][gl]") {
  const auto r = runFsdvln("bench agent --quick --json");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto doc = nlohmann::json::parse(r.out);
  std::vector<std::string> names;
  for (const auto& result : doc["results"]) names.push_back(result["name"]);
  CHECK(names == std::vector<std::string>{"agent.frame_ms", "agent.text_ms", "agent.slow_ms",
                                          "agent.fast_ms", "agent.fast_cached_ms", "agent.text_ms",
                                          "agent.slow_ms", "agent.fast_ms", "agent.fast_cached_ms",
                                          "agent.lockstep_decision_ms", "agent.async_decision_ms",
                                          "agent.async_decision_ms", "agent.eval_min_per_1000"});
  CHECK(doc["results"][0]["params"]["size"] == nlohmann::json::array({96, 96}));
  CHECK(doc["results"][1]["params"]["threads"] == 1);
  CHECK(doc["results"][1]["params"]["text_tokens"] == 119);
  CHECK(doc["results"][8]["params"]["fast_dim"] == 256);
  CHECK(doc["results"][8]["params"]["dit_blocks"] == 6);
  // The runtime's figures: the shipped model over the bench's val_unseen episodes.
  CHECK(doc["results"][9]["params"]["episodes"] == 3);
  CHECK(doc["results"][10]["params"]["fresh"] == "no");
  CHECK(doc["results"][11]["params"]["fresh"] == "yes");
  CHECK(doc["results"][10]["params"]["time_scale"] == 0.01);
  // The evaluation's speed: fsd lockstep with frames on 2 threads, the mean steps beside it.
  CHECK(doc["results"][12]["params"]["episodes"] == 3);
  CHECK(doc["results"][12]["params"]["threads"] == 2);
  CHECK(doc["results"][12]["params"]["steps_mean"].get<double>() > 1);
  CHECK(doc["results"][12]["value"].get<double>() > 0);
  CHECK(doc["results"][9]["repeats"].get<int>() > 10);  // actions measured
}
