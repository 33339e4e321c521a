// The step record of DESIGN.md: one per waypoint, step 0 being the start (action null). The
// simulator fills everything but decision_ms and vlsf_version, which a policy runner sets, and
// vlsf_age_steps and hover_s, which only the dual-system runtime sets.
#pragma once

#include <optional>
#include <string>

#include "sim/actions.h"
#include "worlds/vec.h"

namespace fsd::sim {

enum class EndReason { None, Stop, Collision, StepLimit, OutOfBounds };
// "stop", "collision", "step_limit", "out_of_bounds"; nullptr for None (JSON null).
const char* toString(EndReason r);
// The word back to the reason; nullopt for any other word (None has no word: it is JSON null).
std::optional<EndReason> parseEndReason(const std::string& word);

struct Contact {
  worlds::Vec3 point;
  worlds::Vec3 normal;   // away from the obstacle, towards the UAV
  std::string building;  // the building's id, or "ground"
};

// The safety shield's replacement of a move (agent/runtime/shield.h): what the policy proposed,
// why it was refused (a sim::Hazard word: "collision", "clearance", "altitude") and the least
// clearance to a building along the refused move (within the shield's margin, else the margin).
struct ShieldIntervention {
  Action proposed = Action::Stop;
  std::string reason;
  double min_clearance_m = 0;
};

// What injected faults did at a step (agent/runtime/faults.h): the displacement and yaw error
// of the move (actuation noise and wind together), and how many steps old the frame was that
// the policy decided this step's action on (0: the waypoint's own; dropped or stalled frames).
struct StepFaults {
  worlds::Vec3 offset_m;
  double yaw_deg = 0;
  int frame_age_steps = 0;
};

struct StepRecord {
  int step = 0;
  std::optional<Action> action;  // none for step 0
  worlds::Vec3 position;
  double yaw_deg = 0;     // wrapped to (-180, 180]
  double altitude_m = 0;  // above the ground plane z = 0
  bool collided = false;
  std::optional<Contact> contact;
  std::optional<double> clearance_m;  // none in a world without buildings
  double sim_time_s = 0;
  bool done = false;
  EndReason reason = EndReason::None;
  std::optional<double> decision_ms;
  std::optional<long long> vlsf_version;
  // The dual-system runtime's (written only when set): the steps between the frame of the
  // VL_sf behind this record's action and the waypoint where the action was taken, and the
  // seconds the UAV hovered there waiting for it (in sim_time_s already).
  std::optional<long long> vlsf_age_steps;
  std::optional<double> hover_s;
  // Safety runs (written only when set): the shield's replacement of this record's action, and
  // the faults injected into it.
  std::optional<ShieldIntervention> intervention;
  std::optional<StepFaults> faults;
};

// One compact JSON object, fields in the order of DESIGN.md; lengths rounded to the micrometre
// and times to the microsecond so that records read well and the same steps give the same bytes.
// sim/step_record_json.h gives the JSON value.
std::string stepRecordJson(const StepRecord& record);

// The rounding stepRecordJson applies, for other writers (trajectory, metrics) to share.
double roundForFile(double value, double quantum = 1e-6);

}  // namespace fsd::sim
