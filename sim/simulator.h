// The UAV simulator: pose, motion by the 8 primitives, simulated clock, collisions (swept
// sphere, ground included), bounds and step limit, and the step records of DESIGN.md. It owns
// the collision world, the occupancy map and the clearance index of one world, and lends its
// motion check, clearance and depth to the planner and the safety shield. No GL.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "sim/actions.h"
#include "sim/clearance.h"
#include "sim/collision_world.h"
#include "sim/episode.h"
#include "sim/occupancy.h"
#include "sim/step_record.h"
#include "worlds/camera.h"
#include "worlds/world.h"

namespace fsd::sim {

struct SimulatorConfig {
  // The UAV's radius and the contact margin live in the collision world's configuration, the
  // voxel size in the occupancy map's: one place each, handed on as they are.
  CollisionConfig collision;
  OccupancyConfig occupancy;
  double horizontal_speed = 3;  // m/s
  double vertical_speed = 2;    // m/s
  double yaw_rate_deg = 45;     // deg/s
  // depth() at the current pose: 64 x 64, the camera's other defaults.
  worlds::CameraConfig camera{64, 64};
};

// The first value outside its range, or nullopt: the collision world's and the occupancy map's
// own (findProblem of each), then horizontal_speed and vertical_speed 0.1-100 m/s and
// yaw_rate_deg 1-3600 deg/s (slower, a move's time leaves any sensible episode length; faster,
// no multirotor flies). The camera has the camera's rules (worlds::Camera).
std::optional<RangeProblem> findProblem(const SimulatorConfig& config);

// Where an action takes the UAV when nothing is in the way, and how long it flies: the motion
// Simulator::step executes, for those who must know it in advance (the dual-system runtime's
// fast system decides the next action while the UAV is still flying there).
struct PlannedMove {
  worlds::Vec3 position;
  double yaw_deg = 0;     // wrapped to (-180, 180]
  double duration_s = 0;  // 0 for stop
};
PlannedMove planMove(const SimulatorConfig& config, const worlds::Vec3& position, double yaw_deg,
                     Action action);

// A disturbance of one move (actuation noise, wind; agent/runtime/faults.h): the UAV ends
// `offset_m` away from where the action takes it and `yaw_deg` off its heading. A turn with an
// offset drifts: it is swept like any move. A stop ignores it.
struct MoveDisturbance {
  worlds::Vec3 offset_m;
  double yaw_deg = 0;
};

class Simulator {
 public:
  using Config = SimulatorConfig;

  // Refuses a config out of range and a world whose occupancy tree would be over budget or out
  // of OctoMap's reach (sim::checkOccupancy) before building anything.
  explicit Simulator(worlds::World world, Config config = {});
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  const Config& config() const { return config_; }
  const worlds::World& world() const { return world_; }
  const std::vector<worlds::Primitive>& primitives() const { return clearance_.primitives(); }

  // Starts an episode: its start pose, goal and step limit. Returns step 0, which is already
  // done (collision) when the start overlaps a building or the ground, or out_of_bounds.
  const StepRecord& reset(const Episode& episode);
  const StepRecord& reset(const FilePose& start, std::optional<Goal> goal = std::nullopt,
                          int max_steps = kDefaultMaxSteps);

  // Executes one action; after the end it throws fsd::Error (callers count ignored actions).
  const StepRecord& step(Action action);
  // The same, disturbed; the record carries the disturbance (StepRecord::faults).
  const StepRecord& step(Action action, const MoveDisturbance& disturbance);
  // The clock also runs while the UAV hovers waiting for a decision.
  void addHoverTime(double seconds);

  bool done() const { return !records_.empty() && records_.back().done; }
  const std::vector<StepRecord>& records() const { return records_; }
  const StepRecord& last() const { return records_.back(); }
  // The current pose (yaw in radians) for cameras.
  worlds::Pose pose() const;
  const std::optional<Goal>& goal() const { return goal_; }
  double simTime() const { return sim_time_; }

  // Queries for planners and shields; none changes the episode.
  MoveCheck checkMove(worlds::Vec3 from, worlds::Vec3 to) const {
    return collision_.checkMove(from, to);
  }
  double clearance(worlds::Vec3 p) const { return clearance_.clearance(p); }
  bool inBounds(worlds::Vec3 p) const;
  DepthImage castDepthImage(const worlds::Pose& pose, const worlds::CameraConfig& camera) const {
    return occupancy_.castDepthImage(pose, camera);
  }
  // Depth at the current pose with the configured camera.
  DepthImage depth() const { return castDepthImage(pose(), config_.camera); }

  const CollisionWorld& collisionWorld() const { return collision_; }
  const OccupancyMap& occupancy() const { return occupancy_; }
  const ClearanceIndex& clearanceIndex() const { return clearance_; }

 private:
  StepRecord recordHere(int step, std::optional<Action> action) const;
  const StepRecord& move(Action action, const MoveDisturbance* disturbance);

  Config config_;
  worlds::World world_;
  ClearanceIndex clearance_;
  CollisionWorld collision_;
  OccupancyMap occupancy_;

  worlds::Vec3 position_;
  double yaw_deg_ = 0;
  double sim_time_ = 0;
  int max_steps_ = kDefaultMaxSteps;
  std::optional<Goal> goal_;
  std::vector<StepRecord> records_;
};

}  // namespace fsd::sim
