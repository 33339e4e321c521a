// What the UAV knows of itself (never the goal, the reference or the instruction's answer):
// the SED's input features, from its poses and the actions it executed.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "sim/actions.h"
#include "worlds/vec.h"

namespace fsd::agent::fast {

// The features, in order (docs/internals/agent.md, "State features"):
//   forward_m, left_m, up_m  position relative to the start, in the start's heading frame
//                            (instructions are egocentric: "fly forward, then turn left")
//   sin_yaw, cos_yaw         yaw relative to the start heading
//   altitude_m               height above the ground
//   turns                    turns so far: runs of consecutive turns in one direction, so a
//                            90 deg turn of three turn_left counts once, as a clause names it
//   since_turn_m             horizontal metres flown since the last turn (since the start
//                            before the first): how far into the current clause it is
//   steps                    actions executed so far
inline constexpr int kStateDim = 9;
using StateVector = std::array<double, kStateDim>;
const std::array<const char*, kStateDim>& stateDimNames();

struct UavPose {
  worlds::Vec3 position;  // ENU metres
  double yaw_rad = 0;     // counter-clockwise from +x
  double altitude_m = 0;  // above the ground plane
};
// The pose of a step record (yaw in degrees; altitude above the ground plane z = 0, as the
// records give it).
inline UavPose uavPose(const worlds::Vec3& position, double yaw_deg) {
  return {position, worlds::degToRad(yaw_deg), position.z};
}

// Follows one episode: reset at the start pose, then update after every executed action with
// the pose it reached.
class ProgressTracker {
 public:
  void reset(const UavPose& start);
  void update(sim::Action action, const UavPose& reached);
  StateVector features() const;
  // The executed actions, oldest first.
  const std::vector<sim::Action>& actions() const { return actions_; }

 private:
  UavPose start_, now_;
  std::vector<sim::Action> actions_;
  int turns_ = 0;
  double sinceTurn_m_ = 0;
};

}  // namespace fsd::agent::fast
