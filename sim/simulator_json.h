// The simulator's configuration as a data set's manifest records it ("simulator": {uav_radius,
// horizontal_speed, vertical_speed, yaw_rate_deg, contact_margin, octree_resolution}), so that
// `dataset verify` replays with the simulator the build used. Include only from .cpp files: it
// pulls in nlohmann/json through core/json_reader.h.
#pragma once

#include <string>

#include "core/json_reader.h"
#include "sim/simulator.h"

namespace fsd::sim {

json::Json toJson(const SimulatorConfig& config);
// Reads what toJson writes; errors are one line naming `source` and the field's pointer under
// `pointer`. The four motion fields are required, the margin and the voxel size optional; the
// camera and the fields not written keep their defaults.
SimulatorConfig simulatorConfigFromJson(const std::string& source, const json::Json& value,
                                        const std::string& pointer);

}  // namespace fsd::sim
