// The expert planner: a bounded weighted A* over OpenFly's action lattice (3 m forward moves, 12
// headings 30 deg apart, 3 m climbs and descents) inside an altitude band, keeping a clearance
// margin from every building and asking the simulator's swept check for every move. Its output
// is a sequence of primitive actions; mergeForwards turns runs of forward_3 into forward_6/9.
#pragma once

#include <optional>
#include <vector>

#include "sim/actions.h"
#include "sim/simulator.h"

namespace fsd::instructions {

struct PlannerConfig {
  double min_altitude_m = 10;  // the band the path cruises in (the paper flies low)
  double max_altitude_m = 40;
  double clearance_margin_m = 3;  // least distance from the UAV centre to a building at a waypoint
  double goal_tolerance_m = 3;    // xy distance at which the goal counts as reached (one move)
  int max_expanded = 20000;       // nodes expanded before giving up on a goal
  double heuristic_weight = 1.6;  // weighted A*: a little longer paths, far fewer expansions
  // A turn costs turn_start_cost, each further 30 deg of it turn_step_cost: straight runs and a
  // few clear turns (a person says "turn left", not "veer, veer, veer") rather than zigzags.
  double turn_start_cost = 15;
  double turn_step_cost = 2;
  double vertical_cost = 4.5;  // per 3 m climb or descent, so altitude changes stay rare
};

struct PlanPose {
  worlds::Vec3 position;
  int heading = 0;  // 0..11, yaw = 30 deg x heading
};

struct PlanResult {
  std::vector<sim::Action> actions;  // unmerged (forward_3 only), without the final stop
  int expanded = 0;
  PlanPose end;
};

// Yaw in degrees (wrapped) of a lattice heading, and the heading nearest to a yaw.
double headingYawDeg(int heading);
int headingOf(double yaw_deg);
// The pose one action takes a lattice pose to, with the simulator's own arithmetic.
PlanPose applyAction(const PlanPose& p, sim::Action a);

class Planner {
 public:
  Planner(const sim::Simulator& sim, PlannerConfig config = {});

  const PlannerConfig& config() const { return config_; }
  // A waypoint the planner would accept: in bounds, inside the altitude band, clear by the margin.
  bool validPoint(worlds::Vec3 p) const;
  // A move the planner would accept: the swept check is free and the end is a valid point.
  bool validMove(worlds::Vec3 from, worlds::Vec3 to) const;

  // From `start` to within goal_tolerance (xy) of `goal` at the goal's altitude (the nearest
  // lattice level); nullopt when the cap on expanded nodes is reached first.
  std::optional<PlanResult> plan(const PlanPose& start, worlds::Vec3 goal) const;

 private:
  const sim::Simulator& sim_;
  PlannerConfig config_;
};

// Consecutive forward_3 become forward_9 while three remain, then forward_6 or forward_3.
std::vector<sim::Action> mergeForwards(const std::vector<sim::Action>& actions);

}  // namespace fsd::instructions
