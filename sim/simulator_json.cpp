#include "sim/simulator_json.h"

namespace fsd::sim {

using json::Json;

Json toJson(const SimulatorConfig& c) {
  return Json{{"uav_radius", c.collision.uav_radius},
              {"horizontal_speed", c.horizontal_speed},
              {"vertical_speed", c.vertical_speed},
              {"yaw_rate_deg", c.yaw_rate_deg},
              {"contact_margin", c.collision.contact_margin},
              {"octree_resolution", c.occupancy.resolution_m}};
}

SimulatorConfig simulatorConfigFromJson(const std::string& source, const Json& value,
                                        const std::string& pointer) {
  json::ObjectReader r(source, value, pointer);
  SimulatorConfig c;
  c.collision.uav_radius = r.positive("uav_radius");
  c.horizontal_speed = r.positive("horizontal_speed");
  c.vertical_speed = r.positive("vertical_speed");
  c.yaw_rate_deg = r.positive("yaw_rate_deg");
  c.collision.contact_margin =
      r.optionalNumber("contact_margin").value_or(c.collision.contact_margin);
  c.occupancy.resolution_m =
      r.optionalNumber("octree_resolution").value_or(c.occupancy.resolution_m);
  // The ranges are the config types' own; only the names differ where the manifest's do.
  if (const auto p = findProblem(c)) {
    const std::string key = p->field == "resolution_m" ? "octree_resolution" : p->field;
    r.failAt(key, p->expected);
  }
  return c;
}

}  // namespace fsd::sim
