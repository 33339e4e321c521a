// Scenarios, `fsdvln.scenario/1` (DESIGN.md): what `fsdvln play` plays back — a world (a file,
// or a style and seed to generate one), a start, and what drives the UAV: a script of actions or
// a policy (a model file), either with or without a data set episode that supplies the start,
// goal and instruction, or an episode alone (oracle playback of its reference actions); optional
// instruction, goal, camera and what to dump. `fsdvln fly` saves flights in this format.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "agent/runtime/run_recorder.h"
#include "core/extras.h"
#include "sim/actions.h"
#include "sim/episode.h"
#include "worlds/camera.h"
#include "worlds/generator.h"
#include "worlds/words.h"

namespace fsd::agent {

inline constexpr const char* kScenarioSchema = "fsdvln.scenario/1";

struct EpisodeRef {
  std::string file;       // as written
  std::string file_path;  // resolved against the scenario file
  int index = 0;
};

struct Scenario {
  // The world: a path (as written and resolved), or a generated one; neither when the episode
  // names it.
  std::optional<std::string> world;
  std::string world_path;
  std::optional<worlds::GeneratorConfig> generate;  // style, seed and size; the rest default

  std::optional<sim::FilePose> start;
  // A script or a policy, with or without an episode; an episode alone is oracle playback.
  std::optional<std::vector<sim::Action>> script;
  std::optional<EpisodeRef> episode;
  std::optional<std::string> policy;
  std::optional<std::string> model;   // as written
  std::string model_path;             // resolved against the scenario file
  std::optional<std::uint64_t> seed;  // the policy's sampling seed (default 0)

  std::optional<std::string> instruction;
  std::optional<sim::Goal> goal;
  std::optional<int> max_steps;
  worlds::CameraConfig camera;
  bool camera_given = false;
  DumpSettings dump;
  bool dump_given = false;
  Extras extras;
};

// The scenario's episode (its `episode`, read from the file, or none) with the scenario's world,
// start, goal, instruction and max_steps in place of the episode's (sim::resolveEpisode).
sim::ResolvedEpisode resolveEpisode(const Scenario& scenario);

// Reads and validates; throws fsd::Error "FILE: /pointer: expected ..., got ...".
Scenario loadScenario(const std::string& path);
Scenario parseScenario(const std::string& text, const std::string& label);
// The file text (`world`, `episode.file` written as they were given).
std::string scenarioToJson(const Scenario& scenario);
void saveScenario(const Scenario& scenario, const std::string& path);

}  // namespace fsd::agent
