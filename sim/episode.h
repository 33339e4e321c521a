// Navigation episodes, `fsdvln.episode/1`: one JSON object per line of a `.jsonl` file
// (DESIGN.md). Reading validates every field with one-line "FILE:LINE: /pointer: expected ...,
// got ..." errors; writing is atomic. The world path is relative to the episode file.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/extras.h"
#include "sim/actions.h"
#include "worlds/vec.h"

namespace fsd::sim {

inline constexpr const char* kEpisodeSchema = "fsdvln.episode/1";
inline constexpr double kDefaultGoalRadius = 20;
inline constexpr int kDefaultMaxSteps = 100;

// Text budgets, in characters (UTF-8 code points), refused at load with a one-line error: a
// generated instruction has at most ~700 characters (the 300-episode build's longest: 644) and
// a clause ~250, so 2,000 leaves room for people's own while keeping a montage title and every
// line printed readable; ids (episodes, splits, buildings named as landmarks) are short names;
// a path is at most PATH_MAX.
inline constexpr std::size_t kMaxInstructionChars = 2000;
inline constexpr std::size_t kMaxIdChars = 200;
inline constexpr std::size_t kMaxPathChars = 4096;

// `text` when it has at most `max_chars` characters; otherwise throws fsd::Error
// "SOURCE: POINTER: expected at most MAX characters, got N" (the text itself is not repeated).
std::string requireLength(const std::string& source, const std::string& pointer,
                          const std::string& text, std::size_t max_chars);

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
  std::vector<FilePose> reference_path;   // the start, then one pose per non-stop action
  std::vector<Action> reference_actions;  // ending with stop
  std::vector<std::string> landmarks;
  std::vector<Clause> clauses;
  int max_steps = kDefaultMaxSteps;
  Extras extras;
};

// An episode as one run plays it: a data set episode, or one that a scenario or the command
// line puts together, with their fields merged in by resolveEpisode. The runner, the policy, the
// metrics and the run dump read everything about the episode from here.
struct ResolvedEpisode {
  // `episode.world` is the label the run dump names ("generated:STYLE:SEED" for a generated
  // world, whose world_path is empty).
  Episode episode;
  // A made-up episode may have no goal, and then no metrics; `episode.goal` holds only when set.
  bool has_goal = false;
  std::optional<Goal> goal() const {
    return has_goal ? std::optional<Goal>(episode.goal) : std::nullopt;
  }
};

// What a scenario or the command line puts in place of an episode's fields; what is absent comes
// from the episode, or from the defaults when there is none.
struct EpisodeOverrides {
  std::optional<std::string> world;  // the label; world_path is then the file to load, if any
  std::string world_path;
  std::optional<FilePose> start;
  std::optional<std::string> instruction;
  std::optional<Goal> goal;
  std::optional<double> goal_radius_m;  // a new radius for the episode's own goal
  std::optional<int> max_steps;
};

// The one merge of an episode (nullopt: none, so everything comes from the overrides) with what
// a run puts in its place. The episode's id, reference path, reference actions and clauses stay.
ResolvedEpisode resolveEpisode(std::optional<Episode> base, const EpisodeOverrides& overrides);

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
