#include <catch2/catch.hpp>

#include "agent/runtime/scenario.h"
#include "core/error.h"
#include "support/support.h"

using namespace fsd::agent;

namespace {
std::string errorOf(const std::string& text) {
  try {
    parseScenario(text, "dir/s.json");
  } catch (const fsd::Error& e) {
    return e.what();
  }
  FAIL("accepted: " << text);
  return "";
}
}  // namespace

TEST_CASE("a script scenario reads with its defaults", "[scenario]") {
  const Scenario s = parseScenario(R"({"schema": "fsdvln.scenario/1", "world": "../w.json",
      "start": {"position": [1, 2, 30], "yaw_deg": 270},
      "script": ["ascend", "forward_9", "stop"]})",
                                   "dir/s.json");
  CHECK(*s.world == "../w.json");
  CHECK(s.world_path == "w.json");  // relative to the scenario file
  REQUIRE(s.start);
  CHECK(s.start->yaw_deg == -90);  // wrapped to (-180, 180]
  REQUIRE(s.script);
  CHECK(s.script->size() == 3);
  CHECK(s.script->at(1) == fsd::sim::Action::Forward9);
  CHECK(s.dump.frames);
  CHECK(s.dump.depth);
  CHECK_FALSE(s.dump.video);
  CHECK(s.camera.width == 224);
  CHECK(s.camera.pitch_deg == -10);
}

TEST_CASE("a generated world, an episode, camera and dump settings", "[scenario]") {
  const Scenario s = parseScenario(R"({"schema": "fsdvln.scenario/1",
      "world": {"style": "village", "seed": 4, "size": 300},
      "episode": {"file": "eps.jsonl", "index": 3},
      "camera": {"width": 320, "height": 240, "fov_deg": 80, "pitch_deg": -20},
      "dump": {"video": true, "depth": false}})",
                                   "dir/s.json");
  REQUIRE(s.generate);
  CHECK(s.generate->style == fsd::worlds::Style::Village);
  CHECK(s.generate->seed == 4);
  CHECK(s.generate->size_m == 300);
  REQUIRE(s.episode);
  CHECK(s.episode->file_path == "dir/eps.jsonl");
  CHECK(s.episode->index == 3);
  CHECK(s.camera.width == 320);
  CHECK(s.camera.fov_deg == 80);
  CHECK(s.dump.video);
  CHECK_FALSE(s.dump.depth);
  CHECK(s.dump.frames);
}

TEST_CASE("a scenario round-trips through its file text", "[scenario]") {
  const std::string text = R"({"schema": "fsdvln.scenario/1", "world": "w.json",
      "start": {"position": [1, 2, 30], "yaw_deg": 45}, "instruction": "go",
      "goal": {"position": [50, 0, 20]}, "script": ["turn_left", "stop"], "max_steps": 20,
      "note": "kept"})";
  const Scenario s = parseScenario(text, "s.json");
  const std::string once = scenarioToJson(s);
  CHECK(scenarioToJson(parseScenario(once, "s.json")) == once);
  CHECK(once.find("\"note\": \"kept\"") != std::string::npos);
}

TEST_CASE("bad scenario files get one-line errors naming the field", "[scenario][errors]") {
  CHECK(errorOf(R"({"schema": "fsdvln.scenario/1", "world": "w.json",
      "start": {"position": [0, 0, 10]}, "script": ["forward_9", "jump"]})") ==
        "dir/s.json: /script/1: expected one of stop, forward_3, turn_left, turn_right, ascend, "
        "descend, forward_6, forward_9, got \"jump\"");
  CHECK(errorOf(R"({"schema": "fsdvln.scenario/1", "world": "w.json",
      "start": {"position": [0, 0]}, "script": []})") ==
        "dir/s.json: /start/position: expected an array of 3 numbers, got an array of 2 items");
  CHECK(errorOf(R"({"schema": "fsdvln.scenario/1", "world": "w.json",
      "start": {"position": [0, 0, 1]}})") ==
        "dir/s.json: /: expected a `script` or a `policy` (with or without an `episode`), or an "
        "`episode` alone, got none of them");
  CHECK(errorOf(R"({"schema": "fsdvln.scenario/1", "world": "w.json",
      "start": {"position": [0, 0, 1]}, "script": ["stop"], "policy": "fsd"})") ==
        "dir/s.json: /: expected a `script` or a `policy` (with or without an `episode`), or an "
        "`episode` alone, got both `script` and `policy`");
  CHECK(errorOf(R"({"schema": "fsdvln.scenario/1", "world": "w.json",
      "start": {"position": [0, 0, 1]}, "script": ["stop"], "seed": 3})") ==
        "dir/s.json: /seed: expected no seed without a `policy`, got 3");
  CHECK(errorOf(R"({"schema": "fsdvln.scenario/1", "world": "w.json",
      "start": {"position": [0, 0, 1]}, "policy": "fsd", "seed": -1})") ==
        "dir/s.json: /seed: expected an integer from 0 to 9007199254740992, got -1");
  CHECK(errorOf(R"({"schema": "fsdvln.scenario/1", "world": "w.json", "script": []})") ==
        "dir/s.json: /start: expected a start {position, yaw_deg} (only an episode may leave it "
        "out), got nothing (the field is missing)");
  CHECK(errorOf(R"({"schema": "fsdvln.scenario/1", "start": {"position": [0, 0, 1]},
      "script": []})")
            .find("/world: expected a world file path") != std::string::npos);
  CHECK(errorOf(R"({"schema": "fsdvln.scenario/1", "world": {"style": "moon", "seed": 1},
      "start": {"position": [0, 0, 1]}, "script": []})") ==
        "dir/s.json: /world/style: expected one of downtown, industrial, park, village, harbor, "
        "got \"moon\"");
  CHECK(errorOf(R"({"schema": "fsdvln.scenario/1", "world": "w.json",
      "start": {"position": [0, 0, 1]}, "script": [], "camera": {"width": 0}})") ==
        "dir/s.json: /camera/width: expected an integer from 8 to 4096, got 0");
  CHECK(errorOf(R"({"schema": "fsdvln.scenario/1", "world": "w.json",
      "start": {"position": [0, 0, 1]}, "script": [], "dump": {"video": "yes"}})") ==
        "dir/s.json: /dump/video: expected true or false, got \"yes\"");
  CHECK(errorOf(R"({"schema": "fsdvln.world/1"})") ==
        "dir/s.json: /schema: expected \"fsdvln.scenario/1\", got \"fsdvln.world/1\"");
}

TEST_CASE("a scenario's camera takes the camera's own ranges: fov in (0, 180)",
          "[scenario][errors]") {
  const auto withCamera = [](const std::string& camera) {
    return R"({"schema": "fsdvln.scenario/1", "world": "w.json",
        "start": {"position": [0, 0, 1]}, "script": [], "camera": )" +
           camera + "}";
  };
  // (1, 179) was the scenario's own range once; the camera's is the one range now.
  CHECK(parseScenario(withCamera(R"({"fov_deg": 0.5})"), "s.json").camera.fov_deg == 0.5);
  CHECK(parseScenario(withCamera(R"({"fov_deg": 179.5})"), "s.json").camera.fov_deg == 179.5);
  CHECK(errorOf(withCamera(R"({"fov_deg": 180})")) ==
        "dir/s.json: /camera/fov_deg: expected a number in (0, 180), got 180");
  CHECK(errorOf(withCamera(R"({"fov_deg": 0})")) ==
        "dir/s.json: /camera/fov_deg: expected a number in (0, 180), got 0");
  CHECK(errorOf(withCamera(R"({"pitch_deg": 95.0})")) ==
        "dir/s.json: /camera/pitch_deg: expected a number in [-90, 90], got 95.0");
  // The first bad field is the one named.
  CHECK(errorOf(withCamera(R"({"fov_deg": 200, "pitch_deg": "down"})")) ==
        "dir/s.json: /camera/fov_deg: expected a number in (0, 180), got 200");
}

TEST_CASE("a scenario resolves to one episode: its own fields over the episode's",
          "[scenario][episode]") {
  const Scenario figure4 = loadScenario(fsd::test::sourcePath("scenarios/figure4.json"));
  const fsd::sim::ResolvedEpisode e = resolveEpisode(figure4);
  CHECK(e.episode.episode_id == "figure4");
  CHECK(e.episode.world == "figure4_world.json");
  CHECK(e.episode.world_path == fsd::test::sourcePath("scenarios/figure4_world.json"));
  REQUIRE(e.goal());
  CHECK(e.goal()->position.x == -88);
  CHECK_FALSE(e.episode.clauses.empty());

  const Scenario own = parseScenario(R"({"schema": "fsdvln.scenario/1",
      "world": {"style": "village", "seed": 4}, "start": {"position": [1, 2, 30]},
      "instruction": "up", "max_steps": 9, "script": ["ascend"]})",
                                     "dir/s.json");
  const fsd::sim::ResolvedEpisode g = resolveEpisode(own);
  CHECK(g.episode.world == "generated:village:4");
  CHECK(g.episode.world_path.empty());
  CHECK(g.episode.episode_id.empty());
  CHECK(g.episode.instruction == "up");
  CHECK(g.episode.max_steps == 9);
  CHECK(g.episode.start.position.z == 30);
  CHECK_FALSE(g.goal());
}

TEST_CASE("a policy with its model flies with or without an episode, and a script may take one",
          "[scenario]") {
  const Scenario withEpisode = parseScenario(R"({"schema": "fsdvln.scenario/1",
      "policy": "fsd", "model": "../models/m.safetensors", "seed": 7,
      "episode": {"file": "ds/train.jsonl", "index": 2}})",
                                             "dir/s.json");
  CHECK(*withEpisode.policy == "fsd");
  CHECK(withEpisode.model_path == "models/m.safetensors");
  CHECK(*withEpisode.seed == 7);
  REQUIRE(withEpisode.episode);
  CHECK(withEpisode.episode->index == 2);
  const std::string text = scenarioToJson(withEpisode);
  CHECK(text.find("\"seed\": 7") != std::string::npos);
  CHECK(scenarioToJson(parseScenario(text, "dir/s.json")) == text);

  const Scenario own = parseScenario(R"({"schema": "fsdvln.scenario/1", "world": "w.json",
      "start": {"position": [0, 0, 10]}, "instruction": "fly forward", "policy": "fsd",
      "model": "m.safetensors"})",
                                     "dir/s.json");
  CHECK_FALSE(own.episode);
  CHECK_FALSE(own.seed);
  CHECK(own.model_path == "dir/m.safetensors");

  const Scenario scripted = parseScenario(R"({"schema": "fsdvln.scenario/1",
      "episode": {"file": "ds/train.jsonl"}, "script": ["stop"]})",
                                          "dir/s.json");
  CHECK(scripted.script);
  CHECK(scripted.episode);
}
