// Navigation episodes, `fsdvln.episode/1`: one JSON object per line of a `.jsonl` file
// (DESIGN.md). Reading validates every field with one-line "FILE:LINE: /pointer: expected ...,
// got ..." errors; writing is atomic. The world path is relative to the episode file.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sim/actions.h"
#include "core/extras.h"
#include "worlds/vec.h"

namespace fsd::sim {

inline constexpr const char* kEpisodeSchema = "fsdvln.episode/1";
inline constexpr double kDefaultGoalRadius = 20;
inline constexpr int kDefaultMaxSteps = 100;

// A pose as files write it: yaw in degrees, wrapped to (-180, 180].
struct FilePose {
  worlds::Vec3 position;
  double yaw_deg = 0;
};

struct Goal {
  worlds::Vec3 position;
  double radius_m = kDefaultGoalRadius;
};

struct Clause {
  std::string text;
  int first = 0, last = 0;  // inclusive indices into reference_actions
  Extras extras;
};

struct Episode {
  std::string episode_id;
  std::string world;       // as written in the file
  std::string world_path;  // resolved against the episode file (not written back)
  std::string instruction;
  FilePose start;
  Goal goal;
  std::optional<std::string> split;
  std::vector<FilePose> reference_path;  // the start, then one pose per non-stop action
  std::vector<Action> reference_actions;  // ending with stop
  std::vector<std::string> landmarks;
  std::vector<Clause> clauses;
  int max_steps = kDefaultMaxSteps;
  Extras extras;
};

// Reads every episode of a `.jsonl` file (blank lines skipped); throws fsd::Error naming
// FILE:LINE on the first bad line. Unknown fields are kept and warned about.
std::vector<Episode> loadEpisodes(const std::string& path);
// The same from text; `label` stands for the file (world paths resolve against it).
std::vector<Episode> parseEpisodes(const std::string& text, const std::string& label);
// One episode by 0-based index; an index past the end is an error naming the count.
Episode loadEpisode(const std::string& path, int index);

// One line of JSON (no newline); fields in the order of DESIGN.md, unknown fields after.
std::string episodeToJson(const Episode& episode);
// Writes all episodes, one per line, atomically.
void saveEpisodes(const std::vector<Episode>& episodes, const std::string& path);

}  // namespace fsd::sim
