// `fsdvln safety` end to end: the project's own CI gate on a shipped policy (the shield on, no
// collision allowed), the exit status of a budget exceeded, and bad flags refused with one line
// before anything is written.
#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "run_command.h"

using fsd::test::exampleWorld;
using fsd::test::runFsdvln;
using fsd::test::slurp;
using fsd::test::sourcePath;
namespace fs = std::filesystem;

namespace {
std::string worlds() {
  return "--worlds '" + exampleWorld("downtown") + "' '" + exampleWorld("harbor") + "'";
}
}  // namespace

TEST_CASE("fsdvln safety gates a shipped policy: shield on, no collision", "[tools][safety]") {
  const fsd::test::TempDir dir("safety-cli");
  const auto r =
      runFsdvln("safety " + worlds() + " --families all --episodes 8 --policy reactive --model '" +
                sourcePath("models/reactive.safetensors") +
                "' --max-collision-rate 0 --min-clearance 0.9 --worst 0 --quiet --out '" +
                (dir / "gate") + "'");
  INFO(r.err);
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("wall_start   shield on") != std::string::npos);
  const auto summary = nlohmann::json::parse(slurp(dir / "gate/summary.json"));
  CHECK(summary["budgets"]["passed"] == true);
  CHECK(summary["policy"] == "reactive");
  for (const auto& row : summary["results"]) {
    if (row["shield"] == "on") CHECK(row["collisions"] == 0);
  }
}

TEST_CASE("fsdvln safety exits 1 when a budget is exceeded", "[tools][safety]") {
  const fsd::test::TempDir dir("safety-cli-budget");
  const auto r =
      runFsdvln("safety " + worlds() +
                " --families wall_start --episodes 10 --shield off --policy random "
                "--model '" +
                sourcePath("models/random.safetensors") +
                "' --max-collision-rate 0 --worst 0 --quiet --out '" + (dir / "s") + "'");
  CHECK(r.exit_code == 1);
  CHECK(r.err.find("fsdvln: error: safety: 1 budget(s) exceeded, see ") == 0);
  CHECK(fsd::test::countLines(r.err) == 1);
  // The report is there all the same: it says what failed.
  CHECK(slurp(dir / "s/report.md").find("wall_start (shield off): collision rate") !=
        std::string::npos);
}

TEST_CASE("fsdvln safety refuses bad flags with one line and writes nothing", "[tools][safety]") {
  const fsd::test::TempDir dir("safety-cli-bad");
  const std::string out = " --out '" + (dir / "x") + "'";
  const std::string model = " --model '" + sourcePath("models/random.safetensors") + "'";
  struct Case {
    std::string args, message;
    int code;
  };
  const std::vector<Case> cases = {
      {worlds() + " --families canyon,tunnel" + model,
       "--families: unknown family 'tunnel' (valid: canyon, graze, occluded, perturbed, thin, "
       "wall_start, all)",
       2},
      {worlds() + " --families all --faults 'wind:sped=1'" + model,
       "--faults: 'wind:sped=1': unknown key 'sped' (valid: dir, gust, speed)", 2},
      {worlds() + " --families all --shield sometimes" + model, "--shield", 2},
      {"--families all" + model, "--worlds: the families need at least one world file", 2},
      {worlds() + " --families all --max-collision-rate 2" + model,
       "--max-collision-rate: expected 0 to 1", 2},
      {worlds() + " --families all --policy nobody", "--policy: unknown policy 'nobody'", 2},
      {"--worlds '" + (dir / "none.json") + "' --families thin" + model, "none.json", 1},
      {"--worlds '" + exampleWorld("village") + "' --families canyon" + model,
       "canyon: none of the worlds has a place for it", 1},
  };
  for (const Case& c : cases) {
    const auto r = runFsdvln("safety " + c.args + out);
    INFO(c.args << "\n" << r.err);
    CHECK(r.exit_code == c.code);
    CHECK(r.err.find(c.message) != std::string::npos);
    CHECK(fsd::test::countLines(r.err) == 1);
    CHECK_FALSE(fs::exists(dir / "x"));
  }
}

TEST_CASE("fsdvln safety fuzz cross-checks the simulator on the shipped worlds",
          "[tools][safety]") {
  const auto r = runFsdvln("safety fuzz --worlds '" + exampleWorld("demo") + "' '" +
                           exampleWorld("village") + "' --moves 400 --quiet");
  INFO(r.err);
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("400 moves (") != std::string::npos);
  CHECK(r.out.find("no disagreements") != std::string::npos);
  const auto bad = runFsdvln("safety fuzz --worlds '" + exampleWorld("demo") + "' --moves 0");
  CHECK(bad.exit_code == 2);
  CHECK(bad.err.find("--moves") != std::string::npos);
}
