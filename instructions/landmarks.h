// Landmarks for instructions: the buildings a person would point at from the path — salient,
// near the point in question and visible from it (a ray cast through the simulator's occupancy
// map) — with the words that pick them out: attributes from worlds/describe.h and placement
// relative to the UAV's heading ("on your left", "ahead", "the second of the two ...").
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sim/simulator.h"

namespace fsd::instructions {

enum class Placement { Ahead, Left, Right, Behind };

struct LandmarkConfig {
  double turn_radius_m = 40;     // a landmark for a turn stands this close to the turn point
  double pass_lateral_m = 30;    // a landmark passed on a straight run stands this close to it
  double twin_distance_m = 45;   // two buildings of one description this close read as "the two"
  double unique_radius_m = 150;  // the target's description is unique within this of the goal
  double ahead_half_angle_deg = 35;
};

struct LandmarkMention {
  int building = -1;   // index into World::buildings
  std::string phrase;  // "the red cylindrical tower", "the two grey buildings with ..."
  Placement placement = Placement::Ahead;
  bool plural = false;  // "the two ..." (the UAV reaches a pair)
};

class Landmarks {
 public:
  Landmarks(const sim::Simulator& sim, LandmarkConfig config = {});

  const LandmarkConfig& config() const { return config_; }
  const sim::Simulator& sim() const { return sim_; }
  const std::string& description(int building) const { return descriptions_[building]; }
  // Distance from a point to the building's surface (0 inside).
  double distanceTo(int building, worlds::Vec3 p) const;
  // A ray from `eye` reaches the building (some of its sample points) before anything else.
  bool visible(worlds::Vec3 eye, int building) const;
  // Where the building lies seen from `eye` with heading `yaw_deg`.
  Placement placement(worlds::Vec3 eye, double yaw_deg, int building) const;
  // Whether no other building within unique_radius of `at` has the same description.
  bool uniqueNear(int building, worlds::Vec3 at) const;
  // How much a building stands out: landmark tag, colour, height, shape.
  double salience(int building) const;

  // The landmark that marks a turn at `at` (heading `yaw_deg`, the straight run having begun at
  // `run_start`), never one of `exclude`; nullopt when none is near and visible.
  std::optional<LandmarkMention> forTurn(worlds::Vec3 at, double yaw_deg, worlds::Vec3 run_start,
                                         const std::vector<int>& exclude) const;
  // A landmark passed beside a straight run from `from` to `to` (heading `yaw_deg`).
  std::optional<LandmarkMention> passedOn(worlds::Vec3 from, worlds::Vec3 to, double yaw_deg,
                                          const std::vector<int>& exclude) const;

 private:
  const sim::Simulator& sim_;
  LandmarkConfig config_;
  std::vector<std::string> descriptions_;
  std::vector<std::vector<int>> primitives_;  // per building, indices into sim.primitives()
  std::vector<worlds::Vec3> anchors_;         // per building: footprint centre at mid-height
};

// "the red cylindrical tower" -> "the two red cylindrical towers" (the shape noun pluralised).
std::string pluralPhrase(const worlds::Building& b, const std::string& phrase, const char* count);
// "on your left", "ahead", ... one synonym by `variant`.
std::string placementWords(Placement p, int variant);

}  // namespace fsd::instructions
