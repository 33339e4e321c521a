#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "sim/episode.h"

using namespace fsd::sim;

namespace {
const std::string kGood =
    R"({"schema": "fsdvln.episode/1", "episode_id": "e1", "world": "../worlds/demo.json", )"
    R"("instruction": "fly east", "start": {"position": [0, 0, 10], "yaw_deg": 270}, )"
    R"("goal": {"position": [9, 0, 10]}, "reference_path": [[0, 0, 10, 0], [9, 0, 10, 0]], )"
    R"("reference_actions": ["forward_9", "stop"], "clauses": [{"text": "fly east",)"
    R"( "actions": [0, 1]}], )"
    R"("max_steps": 50, "note": "kept"})";

std::string errorOf(const std::string& text) {
  try {
    parseEpisodes(text, "eps.jsonl");
  } catch (const fsd::Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("episodes read with defaults, resolve the world, and round-trip", "[sim][episode]") {
  std::vector<std::string> warnings;
  auto old = fsd::setWarningSink([&](const std::string& w) { warnings.push_back(w); });
  const auto eps = parseEpisodes(kGood + "\n\n" + kGood + "\n", "data/eps.jsonl");
  fsd::setWarningSink(old);
  REQUIRE(eps.size() == 2);
  const Episode& e = eps[0];
  CHECK(e.world_path == "worlds/demo.json");
  CHECK(e.start.yaw_deg == -90);  // wrapped to (-180, 180]
  CHECK(e.goal.radius_m == 20);
  CHECK(e.max_steps == 50);
  CHECK(e.reference_actions == std::vector<Action>{Action::Forward9, Action::Stop});
  REQUIRE(warnings.size() == 2);
  CHECK(warnings[0] == "data/eps.jsonl:1: /note: unknown field, kept");
  CHECK(warnings[1].rfind("data/eps.jsonl:3:", 0) == 0);

  const std::string line = episodeToJson(e);
  CHECK(line.find("\"note\":\"kept\"") != std::string::npos);
  fsd::setWarningSink([](const std::string&) {});
  const auto again = parseEpisodes(line, "data/eps.jsonl");
  fsd::setWarningSink(nullptr);
  CHECK(episodeToJson(again.at(0)) == line);

  const auto dir = std::filesystem::temp_directory_path() / "fsdvln-test-episodes";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "out.jsonl").string();
  saveEpisodes({e, e}, path);
  fsd::setWarningSink([](const std::string&) {});
  CHECK(loadEpisodes(path).size() == 2);
  CHECK(loadEpisode(path, 1).episode_id == "e1");
  CHECK_THROWS_WITH(loadEpisode(path, 2), Catch::Contains("from 0 to 1, got 2"));
  fsd::setWarningSink(nullptr);
  std::filesystem::remove_all(dir);
}

TEST_CASE("bad episode files give FILE:LINE: /pointer: expected ..., got ...", "[sim][episode]") {
  auto bad = [&](const std::string& from, const std::string& to) {
    std::string t = kGood;
    const auto at = t.find(from);
    REQUIRE(at != std::string::npos);
    t.replace(at, from.size(), to);
    return errorOf("\n" + t);  // line 2
  };
  CHECK(bad("\"yaw_deg\": 270", "\"yaw_deg\": \"east\"") ==
        "eps.jsonl:2: /start/yaw_deg: expected a number, got \"east\"");
  CHECK(bad("[9, 0, 10]}", "[9, 0]}") ==
        "eps.jsonl:2: /goal/position: expected an array of 3 numbers, got an array of 2 items");
  CHECK(bad("\"forward_9\", \"stop\"", "\"forward_9\", \"fly\"")
            .rfind("eps.jsonl:2: /reference_actions/1: expected an action name (stop, forward_3",
                   0) == 0);
  CHECK(bad("\"forward_9\", \"stop\"", "\"forward_9\"") ==
        "eps.jsonl:2: /reference_actions/0: expected \"stop\" as the last reference action, got "
        "\"forward_9\"");
  CHECK(bad("[[0, 0, 10, 0], [9, 0, 10, 0]]", "[[0, 0, 10, 0]]")
            .find("expected a reference_path of 2 poses") != std::string::npos);
  CHECK(
      bad("[0, 1]", "[1, 2]").rfind("eps.jsonl:2: /clauses/0/actions: expected [first, last]", 0) ==
      0);
  CHECK(bad("\"max_steps\": 50", "\"max_steps\": 0") ==
        "eps.jsonl:2: /max_steps: expected an integer from 1 to 1000000, got 0");
  CHECK(
      bad("\"episode_id\": \"e1\", ", "") ==
      "eps.jsonl:2: /episode_id: expected a non-empty string, got nothing (the field is missing)");
  CHECK(bad("fsdvln.episode/1", "fsdvln.episode/2") ==
        "eps.jsonl:2: /schema: expected \"fsdvln.episode/1\", got \"fsdvln.episode/2\"");
  CHECK(errorOf("\n\n{\"schema\": ").rfind("eps.jsonl:3:", 0) == 0);
  CHECK(errorOf("[1]") == "eps.jsonl:1: /: expected an object, got an array of 1 item");
}

TEST_CASE("texts and ids over their budget are refused at load, without being repeated",
          "[sim][episode]") {
  const auto old = fsd::setWarningSink([](const std::string&) {});  // kGood's unknown field
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = kGood;
    const auto at = t.find(from);
    REQUIRE(at != std::string::npos);
    t.replace(at, from.size(), to);
    return errorOf(t);
  };
  const auto quoted = [](std::size_t n, const std::string& unit = "a") {
    std::string s;
    for (std::size_t i = 0; i < n; ++i) s += unit;
    return "\"" + s + "\"";
  };
  // A 4 MB instruction once reached the montage (a 4.8 GB image); now it stops here.
  CHECK(with("\"fly east\", \"start\"", quoted(4 << 20) + ", \"start\"") ==
        "eps.jsonl:1: /instruction: expected at most 2000 characters, got 4194304");
  CHECK(with("\"fly east\", \"start\"", quoted(kMaxInstructionChars + 1) + ", \"start\"") ==
        "eps.jsonl:1: /instruction: expected at most 2000 characters, got 2001");
  CHECK(with("\"fly east\", \"start\"", quoted(kMaxInstructionChars) + ", \"start\"").empty());
  // Characters, not bytes: 2,000 two-byte letters are within the budget.
  CHECK(with("\"fly east\", \"start\"", quoted(kMaxInstructionChars, "\\u00e9") + ", \"start\"")
            .empty());
  CHECK(with("\"fly east\", \"start\"", quoted(kMaxInstructionChars, "\xc3\xa9") + ", \"start\"")
            .empty());
  CHECK(with("\"e1\"", quoted(kMaxIdChars + 1)) ==
        "eps.jsonl:1: /episode_id: expected at most 200 characters, got 201");
  CHECK(with("\"e1\"", quoted(kMaxIdChars)).empty());
  CHECK(with("{\"text\": \"fly east\"", "{\"text\": " + quoted(kMaxInstructionChars + 1)) ==
        "eps.jsonl:1: /clauses/0/text: expected at most 2000 characters, got 2001");
  CHECK(with("\"max_steps\"", "\"split\": " + quoted(kMaxIdChars + 1) + ", \"max_steps\"") ==
        "eps.jsonl:1: /split: expected at most 200 characters, got 201");
  CHECK(with("\"max_steps\"",
             "\"landmarks\": [\"b1\", " + quoted(kMaxIdChars + 1) + "], \"max_steps\"") ==
        "eps.jsonl:1: /landmarks/1: expected at most 200 characters, got 201");
  CHECK(with("\"../worlds/demo.json\"", quoted(kMaxPathChars + 1)) ==
        "eps.jsonl:1: /world: expected at most 4096 characters, got 4097");
  fsd::setWarningSink(old);
}

TEST_CASE("resolveEpisode: overrides win, the episode fills the rest, defaults without one",
          "[sim][episode]") {
  fsd::setWarningSink([](const std::string&) {});
  const Episode base = parseEpisodes(kGood, "data/eps.jsonl").at(0);
  fsd::setWarningSink(nullptr);

  const ResolvedEpisode same = resolveEpisode(base, {});
  CHECK(same.has_goal);
  CHECK(episodeToJson(same.episode) == episodeToJson(base));
  CHECK(same.episode.world_path == "worlds/demo.json");

  EpisodeOverrides o;
  o.world = "other.json";
  o.world_path = "data/other.json";
  o.start = FilePose{{1, 2, 3}, 45};
  o.instruction = "go north";
  o.max_steps = 7;
  o.goal_radius_m = 5;  // the episode's own goal, a new radius
  const ResolvedEpisode r = resolveEpisode(base, o);
  CHECK(r.episode.episode_id == "e1");
  CHECK(r.episode.world == "other.json");
  CHECK(r.episode.world_path == "data/other.json");
  CHECK(r.episode.start.position.y == 2);
  CHECK(r.episode.instruction == "go north");
  CHECK(r.episode.max_steps == 7);
  REQUIRE(r.goal());
  CHECK(r.goal()->position.x == 9);
  CHECK(r.goal()->radius_m == 5);
  CHECK(r.episode.reference_path.size() == 2);
  CHECK(r.episode.reference_actions.size() == 2);
  CHECK(r.episode.clauses.size() == 1);

  o.goal = Goal{{0, 50, 10}, 20};  // a whole goal wins over a radius alone
  CHECK(resolveEpisode(base, o).goal()->radius_m == 20);

  EpisodeOverrides flags;
  flags.start = FilePose{{0, 0, 10}, 0};
  flags.goal_radius_m = 5;  // no goal to apply it to
  const ResolvedEpisode bare = resolveEpisode(std::nullopt, flags);
  CHECK_FALSE(bare.goal());
  CHECK(bare.episode.episode_id.empty());
  CHECK(bare.episode.instruction.empty());
  CHECK(bare.episode.max_steps == kDefaultMaxSteps);
  CHECK(bare.episode.reference_actions.empty());
  flags.goal = Goal{{0, 50, 10}, 20};
  CHECK(resolveEpisode(std::nullopt, flags).goal()->position.y == 50);
}
