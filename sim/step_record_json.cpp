#include "sim/step_record_json.h"

#include <cmath>

namespace fsd::sim {

const char* toString(EndReason r) {
  switch (r) {
    case EndReason::None: return nullptr;
    case EndReason::Stop: return "stop";
    case EndReason::Collision: return "collision";
    case EndReason::StepLimit: return "step_limit";
    case EndReason::OutOfBounds: return "out_of_bounds";
  }
  return nullptr;
}

std::optional<EndReason> parseEndReason(const std::string& word) {
  for (EndReason r :
       {EndReason::Stop, EndReason::Collision, EndReason::StepLimit, EndReason::OutOfBounds}) {
    if (word == toString(r)) return r;
  }
  return std::nullopt;
}

double roundForFile(double value, double quantum) {
  if (!std::isfinite(value)) return value;
  // Dividing by the whole number 1 / quantum gives the double nearest the decimal, which
  // prints short (6.611874, not 6.611873999999999).
  const double scale = std::round(1.0 / quantum);
  const double r = std::round(value * scale) / scale;
  return r == 0 ? 0.0 : r;  // no "-0"
}

namespace {
json::Json vec3(worlds::Vec3 v) {
  return json::Json::array({roundForFile(v.x), roundForFile(v.y), roundForFile(v.z)});
}
}  // namespace

json::Json stepRecordToJson(const StepRecord& r) {
  json::Json j;
  j["step"] = r.step;
  j["action"] = r.action ? json::Json(toString(*r.action)) : json::Json(nullptr);
  j["pose"] = {{"position", vec3(r.position)}, {"yaw_deg", roundForFile(r.yaw_deg)}};
  j["altitude_m"] = roundForFile(r.altitude_m);
  j["collided"] = r.collided;
  if (r.contact) {
    j["contact"] = {{"point", vec3(r.contact->point)},
                    {"normal", vec3(r.contact->normal)},
                    {"building", r.contact->building}};
  } else {
    j["contact"] = nullptr;
  }
  j["clearance_m"] = r.clearance_m ? json::Json(roundForFile(*r.clearance_m)) : json::Json(nullptr);
  j["sim_time_s"] = roundForFile(r.sim_time_s);
  j["done"] = r.done;
  const char* reason = toString(r.reason);
  j["reason"] = reason ? json::Json(reason) : json::Json(nullptr);
  j["decision_ms"] =
      r.decision_ms ? json::Json(roundForFile(*r.decision_ms, 1e-3)) : json::Json(nullptr);
  j["vlsf_version"] = r.vlsf_version ? json::Json(*r.vlsf_version) : json::Json(nullptr);
  // Added fields (docs/formats.md): only the dual-system runtime's records carry them.
  if (r.vlsf_age_steps) j["vlsf_age_steps"] = *r.vlsf_age_steps;
  if (r.hover_s) j["hover_s"] = roundForFile(*r.hover_s);
  if (r.intervention) {
    j["intervention"] = {{"proposed", toString(r.intervention->proposed)},
                         {"reason", r.intervention->reason},
                         {"min_clearance_m", roundForFile(r.intervention->min_clearance_m)}};
  }
  if (r.faults) {
    j["faults"] = {{"offset_m", vec3(r.faults->offset_m)},
                   {"yaw_deg", roundForFile(r.faults->yaw_deg)},
                   {"frame_age_steps", r.faults->frame_age_steps}};
  }
  return j;
}

std::string stepRecordJson(const StepRecord& r) {
  return stepRecordToJson(r).dump();
}

}  // namespace fsd::sim
