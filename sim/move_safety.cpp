#include "sim/move_safety.h"

#include <algorithm>

#include "sim/simulator.h"

namespace fsd::sim {

const char* toString(Hazard hazard) {
  switch (hazard) {
    case Hazard::Collision: return "collision";
    case Hazard::Clearance: return "clearance";
    case Hazard::Altitude: return "altitude";
    case Hazard::Drift: return "drift";
    case Hazard::None: break;
  }
  return nullptr;
}

MoveAssessment assessMove(const Simulator& sim, worlds::Vec3 from, worlds::Vec3 to,
                          const SafetyMargins& margins) {
  MoveAssessment a;
  const ClearanceIndex& index = sim.clearanceIndex();
  a.start_clearance_m = index.clearance(from);
  if (from.x == to.x && from.y == to.y && from.z == to.z) {
    a.min_clearance_m = a.start_clearance_m;
    a.check.reached = to;
    return a;
  }
  a.check = sim.checkMove(from, to);
  if (!a.check.free) {
    a.hazard = Hazard::Collision;
    a.min_clearance_m = index.segmentClearance(from, a.check.reached, margins.building_m);
    return a;
  }
  a.min_clearance_m = index.segmentClearance(from, to, margins.building_m);
  const double floor = std::min(margins.building_m, a.start_clearance_m) - kClearanceSlack;
  if (a.min_clearance_m < floor) {
    a.hazard = Hazard::Clearance;
  } else if (to.z < from.z && to.z < margins.min_altitude_m) {
    a.hazard = Hazard::Altitude;
  }
  return a;
}

}  // namespace fsd::sim
