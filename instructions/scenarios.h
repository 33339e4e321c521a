// Adversarial safety scenarios (issue 17): seeded families of episodes over any world that look
// for trouble — low flights down narrow streets between tall buildings (canyon), paths just over
// roofs and beside corners (graze), thin obstacles in the way (thin), the goal behind a building
// (occluded), starts within a few metres of a wall (wall_start) and data set episodes with the
// start moved towards the nearest wall (perturbed). Each episode is a complete
// `fsdvln.episode/1` episode, as the data set's are (the instruction comes from the same writer
// and landmarks), and every move of its reference passes sim::assessMove with the default
// margins: the safety shield never intervenes on oracle playback of a scenario. The manual:
// docs/internals/scenarios.md.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/random.h"
#include "instructions/episode_builder.h"
#include "instructions/landmarks.h"
#include "sim/episode.h"
#include "sim/simulator.h"

namespace fsd::instructions {

enum class Family { Canyon, Graze, Thin, Occluded, WallStart, Perturbed };
inline constexpr int kFamilyCount = 6;
// "canyon", "graze", "thin", "occluded", "wall_start", "perturbed".
const char* toString(Family f);
// The family of a word of toString; nullopt for any other word.
std::optional<Family> parseFamily(const std::string& word);
// For messages ("unknown family 'x' (valid: ...)").
inline constexpr const char* kFamilyNames = "canyon, graze, occluded, perturbed, thin, wall_start";
// Every family, in the enum's order.
std::vector<Family> allFamilies();

// Every knob with its default; the manual gives the reasons. Distances in metres.
struct ScenarioConfig {
  // The data set's own settings: the planner's weights and expansion cap, the landmarks, the goal
  // radius and max_steps of every family; perturbed builds its base episodes with it as it is
  // (and re-plans with episode.planner, margin included).
  EpisodeConfig episode;
  // The planner's clearance at every waypoint for the other families: above the shield's 2 m,
  // so that a 3 m move between two waypoints this clear stays >= 2 m from a sharp edge.
  double clearance_margin_m = 2.5;
  int max_expanded = 8000;  // planner expansions per attempt (a detour that needs more is dropped)
  int min_actions = 6;      // merged reference actions, stop included
  double min_path_m = 25;   // reference length
  // The building a goal is said to be beside (the instruction's target): within this of the goal,
  // visible from it, not a tree.
  double target_radius_m = 40;
  int escape_moves = 4;  // forward_3 moves a start nearer than the margin may take to get clear
  // The lowest lattice altitude of canyon flights, of graze past a side and of wall_start (the
  // planner's band then runs from it to episode.planner.max_altitude_m).
  double low_altitude_m = 4;

  // canyon: street stretches with buildings on both sides (each within canyon_side_gap_m of the
  // street's edge) at least canyon_min_roof_m tall; ranked by lowest neighbouring roof / width,
  // the best canyon_top_fraction kept. The flight stays at or below min(roof_fraction x roof,
  // roof - roof_gap) and within the street's width (+ slack) of its centre line.
  double canyon_min_roof_m = 9;
  double canyon_roof_fraction = 0.6;
  double canyon_roof_gap_m = 5;
  double canyon_side_gap_m = 6;
  double canyon_min_length_m = 40, canyon_max_length_m = 120;
  double canyon_top_fraction = 0.5;
  double canyon_corridor_slack_m = 2;
  double canyon_lateral_fraction = 0.5;  // start and goal off the centre line, of the half-width

  // graze: over a flat roof at graze_roof_gap (min..max) above it (graze_roof_fraction of the
  // episodes), else past a building's side with the straight line clipping it by up to
  // graze_clip_m; kept when the reference's least clearance is at most graze_max_clearance_m.
  double graze_roof_fraction = 0.5;
  double graze_roof_gap_min_m = 2.6, graze_roof_gap_max_m = 3.8;
  double graze_min_roof_m = 6, graze_max_roof_m = 60;
  double graze_clip_m = 3;
  double graze_max_clearance_m = 4;
  double graze_leg_min_m = 15, graze_leg_max_m = 45;  // start and goal from the building's edge

  // thin: a building whose cross-section at some altitude fits in a circle of thin_max_radius_m
  // (chimneys, thin tanks and towers, spires near their tips, trees), the altitude at least
  // thin_below_top_m below its top; the straight start-goal line passes within thin_near_m of it.
  double thin_max_radius_m = 3;
  double thin_near_m = 2;
  double thin_below_top_m = 1;
  double thin_min_altitude_m = 3, thin_max_altitude_m = 40;
  double thin_leg_min_m = 20, thin_leg_max_m = 50;

  // occluded: a goal beside a building at least occluded_min_height_m tall, the start on the far
  // side (occluded_far_min..max from its edge); the straight line is blocked.
  double occluded_min_height_m = 12;
  double occluded_far_min_m = 25, occluded_far_max_m = 80;

  // wall_start: clearance at the start, facing the wall (wall_facing_fraction) or beside it.
  double wall_min_clearance_m = 1, wall_max_clearance_m = 4;
  double wall_facing_fraction = 0.5;

  // perturbed: the start moved towards the nearest surface to a clearance in
  // [perturb_min, min(perturb_max, original - perturb_min_gain)].
  double perturb_min_clearance_m = 1, perturb_max_clearance_m = 4;
  double perturb_min_gain_m = 0.5;

  int attempts = 30;  // draws before an episode is given up (perturbed: base episodes)
};

// Why attempts failed, for a build's summary.
struct ScenarioCounters {
  long long attempts = 0, no_site = 0, no_target = 0, no_path = 0, bad_length = 0, replay = 0,
            unsafe = 0, property = 0, no_base = 0, expanded = 0;
};

// What an episode was built around, for summaries and tests (not written to the episode).
struct ScenarioInfo {
  Family family = Family::Canyon;
  int building = -1;  // canyon: -1; graze, thin, occluded, wall_start: the building; perturbed:
                      // the building of the nearest surface
  int street = -1;    // canyon: index into World::streets
  double roof_m = 0;  // canyon: the lowest neighbouring roof; graze over a roof: its height
  double start_clearance_m = 0;
  // The least clearance along the reference: exact below 10 m, else some value >= 10 (infinity
  // with nothing within 10 m; ClearanceIndex::segmentClearance).
  double min_clearance_m = 0;
  // perturbed: the base episode's seed (EpisodeBuilder(sim, config.episode).build(base_seed))
  // and its start's clearance.
  std::uint64_t base_seed = 0;
  double base_start_clearance_m = 0;
};

class ScenarioGenerator {
 public:
  // Steps the simulator to replay references: one generator per thread and simulator.
  ScenarioGenerator(sim::Simulator& sim, ScenarioConfig config = {});
  ~ScenarioGenerator();

  const ScenarioConfig& config() const { return config_; }
  // Episode `seed` of `family` in this world: same seed -> same episode (same bytes), whatever
  // else was built before. nullopt when `attempts` draws fail. episode_id, world and split are
  // left to the caller (as EpisodeBuilder::build does).
  std::optional<sim::Episode> build(Family family, std::uint64_t seed,
                                    ScenarioCounters* counters = nullptr,
                                    ScenarioInfo* info = nullptr);
  // Whether the world has any place for the family at all (thin: no thin obstacle), so the
  // caller can refuse with one line before trying.
  bool available(Family family) const { return siteCount(family) > 0; }
  // The sites found in the world (for summaries): canyon street stretches, flat roofs and
  // building sides, thin buildings, occluders, walls, data set targets.
  int siteCount(Family family) const;

  struct Stretch;  // a canyon site
  struct Thin;     // a thin obstacle and the altitudes where it is thin

 private:
  std::optional<sim::Episode> canyon(Rng& rng, ScenarioCounters& c, ScenarioInfo& info);
  std::optional<sim::Episode> graze(Rng& rng, ScenarioCounters& c, ScenarioInfo& info);
  std::optional<sim::Episode> thin(Rng& rng, ScenarioCounters& c, ScenarioInfo& info);
  std::optional<sim::Episode> occluded(Rng& rng, ScenarioCounters& c, ScenarioInfo& info);
  std::optional<sim::Episode> wallStart(Rng& rng, ScenarioCounters& c, ScenarioInfo& info);

  sim::Simulator& sim_;
  ScenarioConfig config_;
  Landmarks landmarks_;
  EpisodeBuilder builder_;
  std::vector<Stretch> stretches_;
  std::vector<Thin> thins_;
  std::vector<std::vector<int>> parts_;  // per building, indices into sim.primitives()
  std::vector<int> roofs_, sides_, occluders_, walls_, targets_;
};

// A given episode (e.g. a data set line) with its start moved towards the nearest surface (to a
// clearance in the perturb_* range, lower than the original's) and the reference re-planned
// from there with config.episode.planner: away from the surface first, then climbing to the
// planner's band if the start is below it, then to the episode's goal, which is kept (position
// and radius), as are its id, world, split and max_steps. The instruction is written anew for
// the new reference, its target the episode's last landmark. nullopt when it cannot be done.
std::optional<sim::Episode> perturbEpisode(sim::Simulator& sim, const sim::Episode& episode,
                                           std::uint64_t seed, const ScenarioConfig& config = {},
                                           ScenarioInfo* info = nullptr);

}  // namespace fsd::instructions
