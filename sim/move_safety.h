// Whether a move keeps its distance: the one rule the safety shield (agent/runtime) applies and
// that every safety scenario's reference path (instructions/) obeys, so that oracle playback of
// those references never meets the shield. A move is hazardous when
//   collision  the swept sphere is blocked (Simulator::checkMove: a building or the ground);
//   clearance  somewhere along it the exact clearance to a building drops below the margin, and
//              below the clearance at its start (a move that comes no closer than the UAV already
//              is, away from a wall or along it, is allowed, so a start near a wall can leave);
//   altitude   a descent ends below the minimum altitude (the ground itself is the sweep's: a UAV
//              on the ground takes off, and flies level, freely).
// A turn or a stop never moves the UAV and is never hazardous.
#pragma once

#include <optional>

#include "sim/collision_world.h"
#include "worlds/vec.h"

namespace fsd::sim {

class Simulator;

struct SafetyMargins {
  double building_m = 2;      // least clearance to a building along a move
  double min_altitude_m = 2;  // least altitude a descent may end at
};

// Drift is the shield's (agent/runtime/shield.h): under declared noise and wind a move, or a
// turn, that could be carried into a building or the ground.
enum class Hazard { None, Collision, Clearance, Altitude, Drift };
// "collision", "clearance", "altitude", "drift"; nullptr for None.
const char* toString(Hazard hazard);

struct MoveAssessment {
  Hazard hazard = Hazard::None;
  double start_clearance_m = 0;  // at `from` (+infinity in a world without buildings)
  // The least clearance along the move when it is below the margin, else some value >= the
  // margin (ClearanceIndex::segmentClearance's reach).
  double min_clearance_m = 0;
  MoveCheck check;  // the swept check
};

// The slack below min(margin, start clearance) that still counts as "no closer": rounding of
// positions in files and of the clearance search, far below anything a sensor would tell apart.
inline constexpr double kClearanceSlack = 1e-3;

// The move from `from` to `to` (a translation; `to == from` is a turn or a stop).
MoveAssessment assessMove(const Simulator& sim, worlds::Vec3 from, worlds::Vec3 to,
                          const SafetyMargins& margins = {});

}  // namespace fsd::sim
