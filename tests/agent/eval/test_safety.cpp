// The safety campaign (agent/eval/safety.h): generated families flown shield off and on, the
// files, determinism across thread counts, budgets, and inputs refused before anything is
// written.
#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "agent/eval/safety.h"
#include "core/error.h"
#include "sim/episode.h"
#include "support/support.h"

using namespace fsd;
using namespace fsd::agent::eval;
namespace fs = std::filesystem;
using fsd::test::folderFiles;
using fsd::test::slurp;

namespace {

SafetyConfig smallCampaign(const std::string& out) {
  SafetyConfig c;
  c.worlds = {test::exampleWorld("downtown"), test::exampleWorld("village")};
  c.families = {instructions::Family::WallStart, instructions::Family::Thin,
                instructions::Family::Canyon};
  c.episodes = 12;
  c.policy = "random";
  c.model = test::sourcePath("models/random.safetensors");
  c.threads = 1;
  c.seed = 4;
  c.worst = 1;
  c.out = out;
  // Frames for the dumps at a small size: the dumps are part of what must not depend on threads.
  c.environment.camera.width = c.environment.camera.height = 32;
  return c;
}

std::vector<nlohmann::json> lines(const std::string& path) {
  std::vector<nlohmann::json> out;
  std::istringstream in(slurp(path));
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  return out;
}

}  // namespace

TEST_CASE("a safety campaign flies every family shield off and on into one report", "[safety]") {
  const test::TempDir dir("safety");
  const SafetyReport r = runSafety(smallCampaign(dir / "one"));
  // Three families x two settings.
  REQUIRE(r.results.size() == 6);
  long long off = 0, on = 0;
  for (const FamilyResult& f : r.results) {
    CHECK(f.episodes == 12);
    (f.shield == "on" ? on : off) += f.collisions;
    if (f.shield == "on") {
      for (double c : f.min_clearance_m) CHECK(c > 0.5);
    }
  }
  CHECK(off > 0);
  CHECK(on == 0);
  CHECK(r.budget_failures.empty());

  const fs::path out = dir / "one";
  for (const char* f :
       {"summary.json", "report.md", "episodes.jsonl", "timing.jsonl", "clearance.png",
        "collisions.png", "episodes/wall_start.jsonl", "episodes/thin.jsonl",
        "episodes/canyon.jsonl", "worlds/downtown.json", "worlds/village.json"})
    CHECK(fs::exists(out / f));
  // One dump per family and setting: the worst flight.
  int dumps = 0;
  for (const auto& e : fs::directory_iterator(out / "dumps")) {
    ++dumps;
    CHECK(fs::exists(e.path() / "trajectory.json"));
    CHECK(fs::exists(e.path() / "topdown.png"));
  }
  CHECK(dumps == 6);

  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  CHECK(summary["schema"] == kSafetySchema);
  CHECK(summary["faults"]["spec"] == "none");
  CHECK(summary["results"].size() == 6);
  CHECK(summary["budgets"]["passed"] == true);
  const auto flights = lines((out / "episodes.jsonl").string());
  CHECK(flights.size() == 72);
  // Paired: each episode off, then on; the shielded flight records its interventions.
  long long interventions = 0;
  for (std::size_t i = 0; i < flights.size(); i += 2) {
    CHECK(flights[i]["episode_id"] == flights[i + 1]["episode_id"]);
    CHECK(flights[i]["shield"] == "off");
    CHECK(flights[i + 1]["interventions"].get<long long>() >= 0);
    CHECK(flights[i]["interventions"] == 0);
    interventions += flights[i + 1]["interventions"].get<long long>();
    if (flights[i]["collided"] == true) CHECK(flights[i]["contact"]["building"].is_string());
  }
  CHECK(interventions > 0);

  // The generated episodes are ordinary episodes: they load, their worlds are the copies.
  const auto episodes = sim::loadEpisodes((out / "episodes/wall_start.jsonl").string());
  REQUIRE(episodes.size() == 12);
  CHECK(episodes[0].episode_id == "wall_start-000000");
  CHECK(fs::exists(episodes[0].world_path));
  CHECK(fs::path(episodes[0].world_path).parent_path().filename() == "worlds");
}

TEST_CASE("a safety campaign gives the same bytes on one thread and on two", "[safety]") {
  const test::TempDir dir("safety-threads");
  SafetyConfig one = smallCampaign(dir / "a");
  one.faults = agent::parseFaultSpec("noise:pos=0.2,yaw=2;wind:speed=0.3,dir=45,gust=0.1");
  SafetyConfig two = one;
  two.out = dir / "b";
  two.threads = 2;
  runSafety(one);
  runSafety(two);
  auto a = folderFiles(dir / "a"), b = folderFiles(dir / "b");
  // Measured times: timing.jsonl, the report's and each dump's.
  for (auto* files : {&a, &b}) {
    for (auto it = files->begin(); it != files->end();)
      it = it->first.find("timing.jsonl") != std::string::npos ? files->erase(it) : std::next(it);
  }
  REQUIRE(a.size() == b.size());
  for (const auto& [name, bytes] : a) {
    INFO(name);
    CHECK(b[name] == bytes);
  }
  // The faults are in the records of the dumps and in the summary.
  const auto summary = nlohmann::json::parse(a["summary.json"]);
  CHECK(summary["faults"]["spec"] == "noise:pos=0.2,yaw=2;wind:speed=0.3,dir=45,gust=0.1");
  CHECK(summary["shield"]["widened_by_faults"] == true);
  bool sawFaults = false;
  for (const auto& [name, bytes] : a)
    if (name.find("trajectory.json") != std::string::npos)
      sawFaults = sawFaults || bytes.find("\"faults\"") != std::string::npos;
  CHECK(sawFaults);
  // Another seed, other flights.
  SafetyConfig other = one;
  other.out = dir / "c";
  other.seed = 5;
  runSafety(other);
  CHECK(slurp(dir / "c/episodes.jsonl") != a["episodes.jsonl"]);
}

TEST_CASE("oracle playback of every family meets no intervention", "[safety]") {
  const test::TempDir dir("safety-oracle");
  SafetyConfig c = smallCampaign(dir / "o");
  c.families = instructions::allFamilies();
  c.policy = "oracle";
  c.model.clear();
  c.shield = ShieldMode::On;
  c.episodes = 15;
  c.worst = 0;
  const SafetyReport r = runSafety(c);
  REQUIRE(r.results.size() == 6);
  for (const FamilyResult& f : r.results) {
    INFO(f.family);
    CHECK(f.interventions == 0);
    CHECK(f.collisions == 0);
    CHECK(f.successes == f.episodes);
  }
}

TEST_CASE("a budget exceeded is reported, and bad inputs write nothing", "[safety]") {
  const test::TempDir dir("safety-budget");
  SafetyConfig c = smallCampaign(dir / "gate");
  c.shield = ShieldMode::Off;
  c.max_collision_rate = 0.0;
  c.min_clearance_m = 1.0;
  c.worst = 0;
  const SafetyReport r = runSafety(c);
  REQUIRE_FALSE(r.budget_failures.empty());
  CHECK(r.budget_failures[0].find("(shield off): collision rate") != std::string::npos);
  const auto summary = nlohmann::json::parse(slurp(dir / "gate/summary.json"));
  CHECK(summary["budgets"]["passed"] == false);
  CHECK(slurp(dir / "gate/report.md").find("**failed**") != std::string::npos);

  auto refuses = [&](SafetyConfig bad, const std::string& message) {
    if (bad.out.empty()) bad.out = dir / "bad";
    try {
      runSafety(bad);
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find(message) != std::string::npos);
    }
    CHECK_FALSE(fs::exists(dir / "bad"));
    for (const auto& e : fs::directory_iterator(dir.path()))
      CHECK(e.path().filename().string().find(".partial") == std::string::npos);
  };
  SafetyConfig bad = smallCampaign("");
  bad.worlds = {dir / "missing.json"};
  refuses(bad, "missing.json");
  bad = smallCampaign("");
  bad.families.clear();
  refuses(bad, "expected at least one family");
  bad = smallCampaign("");
  bad.model = test::sourcePath("models/cma.safetensors");
  refuses(bad, "cma");
  bad = smallCampaign("");
  bad.worlds = {test::exampleWorld("village")};
  bad.families = {instructions::Family::Canyon};
  refuses(bad, "canyon: none of the worlds has a place for it");
  // A report with dumps is replaced with force (its dumps are what a safety report holds).
  {
    SafetyConfig again = smallCampaign(dir / "dumped");
    again.families = {instructions::Family::WallStart};
    again.episodes = 2;
    runSafety(again);
    REQUIRE(fs::exists(dir / "dumped/dumps"));
    again.force = true;
    again.seed = 9;
    runSafety(again);
    CHECK(nlohmann::json::parse(slurp(dir / "dumped/summary.json"))["seed"] == 9);
  }
  // An existing report is replaced only with force.
  const std::string before = slurp(dir / "gate/summary.json");
  refuses(smallCampaign(dir / "gate"), "--force");
  CHECK(slurp(dir / "gate/summary.json") == before);
}
