// One navigation episode from a seed, the way OpenFly makes its data: a target landmark and a
// goal beside it, a start over a street (or on the ground, with a climb first), the expert path
// between them, its merged primitive actions replayed through the simulator for the reference
// poses, and an instruction grounded in the landmarks along the way.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "core/random.h"
#include "instructions/landmarks.h"
#include "instructions/planner.h"
#include "sim/episode.h"

namespace fsd::instructions {

struct EpisodeConfig {
  PlannerConfig planner;
  LandmarkConfig landmarks;
  double min_path_m = 50, max_path_m = 150;  // the reference's length (the paper's range)
  double min_start_goal_m = 40, max_start_goal_m = 115;  // straight xy distance tried
  int min_actions = 18;                  // merged actions, stop included (the paper: 20-50)
  double ground_start_fraction = 0.4;    // starts on the ground that climb first
  double ground_altitude_m = 1;          // the UAV's centre when it sits on the ground
  double straight_keep_fraction = 0.25;  // a turn-free reference is kept this often, else redrawn
  double goal_min_gap_m = 4, goal_max_gap_m = 20;  // goal distance from the target's surface
  double landmark_target_fraction = 0.6;           // targets drawn from landmark-tagged buildings
  double goal_radius_m = sim::kDefaultGoalRadius;
  int max_steps = sim::kDefaultMaxSteps;
  int attempts = 40;  // draws of target, goal and start before an episode is given up
};

// Why attempts failed, for the build's summary.
struct BuildCounters {
  long long attempts = 0, no_goal = 0, no_start = 0, no_path = 0, bad_length = 0, straight = 0,
            replay = 0, expanded = 0;
};

class EpisodeBuilder {
 public:
  // The simulator is stepped to replay references: one builder per thread and simulator.
  EpisodeBuilder(sim::Simulator& sim, EpisodeConfig config = {});

  const EpisodeConfig& config() const { return config_; }
  const Landmarks& landmarks() const { return landmarks_; }
  // Episode `seed`: same seed, same episode. episode_id, world and split are left to the caller.
  // nullopt when `attempts` draws all fail.
  std::optional<sim::Episode> build(std::uint64_t seed, BuildCounters* counters = nullptr);

 private:
  sim::Simulator& sim_;
  EpisodeConfig config_;
  Planner planner_;
  Landmarks landmarks_;
  std::vector<int> landmark_targets_, other_targets_;
};

// The episode of a replayed reference (`merged` ending with stop, `poses` its replay, start
// first): the instruction written for it (instructions/writer.h, drawing from `rng`), start, goal,
// reference path and actions, landmarks, clauses and step limit. episode_id, world and split are
// left to the caller.
sim::Episode episodeFromReference(const Landmarks& landmarks, const sim::FilePose& start,
                                  std::vector<sim::Action> merged, std::vector<sim::FilePose> poses,
                                  bool ground_start, int target, const sim::Goal& goal,
                                  int max_steps, Rng& rng);

// The reference poses an action list reaches from `start` through Simulator::step (start first,
// then one per action other than stop); nullopt if a step collides or leaves the bounds.
std::optional<std::vector<sim::FilePose>> replayActions(sim::Simulator& sim,
                                                        const sim::FilePose& start,
                                                        const std::vector<sim::Action>& actions);

}  // namespace fsd::instructions
