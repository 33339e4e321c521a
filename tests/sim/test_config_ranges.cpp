// Every value of the simulator's configuration has one range, in the type that owns it
// (CollisionConfig, OccupancyConfig, SimulatorConfig): the components refuse values outside
// it, and the manifest reader points at the field with the same range.
#include <catch2/catch.hpp>
#include <string>

#include "core/error.h"
#include "core/json_reader.h"
#include "sim/collision_world.h"
#include "sim/simulator.h"
#include "sim/simulator_json.h"
#include "sim_test_worlds.h"

using namespace fsd::sim;
using fsd::json::Json;

namespace {

std::string readError(const std::string& text) {
  try {
    simulatorConfigFromJson("manifest.json", fsd::json::parse(text, "manifest.json"), "/simulator");
  } catch (const fsd::Error& e) {
    return e.what();
  }
  return "accepted";
}

// The manifest's simulator object with one field replaced.
std::string with(const std::string& field, const std::string& value) {
  Json j = toJson(SimulatorConfig{});
  j[field] = Json::parse(value);
  return j.dump();
}

std::string simulatorError(const SimulatorConfig& c) {
  try {
    Simulator sim(fsd::test::testCity(), c);
  } catch (const fsd::Error& e) {
    return e.what();
  }
  return "built";
}

}  // namespace

TEST_CASE("the manifest's simulator fields are read with the config types' ranges",
          "[sim][config]") {
  CHECK(readError(toJson(SimulatorConfig{}).dump()) == "accepted");
  // A negative margin let a blocked move end inside the building.
  CHECK(readError(with("contact_margin", "-100")) ==
        "manifest.json: /simulator/contact_margin: expected a number from 0 to 1 metres, got -100");
  // 1 mm voxels: the octree of any city would not fit in memory.
  CHECK(readError(with("octree_resolution", "0.001")) ==
        "manifest.json: /simulator/octree_resolution: expected a number from 0.01 to 10 metres, "
        "got 0.001");
  CHECK(readError(with("uav_radius", "1e9")) ==
        "manifest.json: /simulator/uav_radius: expected a number from 0.01 to 10 metres, got "
        "1000000000.0");
  CHECK(readError(with("horizontal_speed", "1e-300")) ==
        "manifest.json: /simulator/horizontal_speed: expected a number from 0.1 to 100 m/s, got "
        "1e-300");
  CHECK(readError(with("vertical_speed", "500")) ==
        "manifest.json: /simulator/vertical_speed: expected a number from 0.1 to 100 m/s, got 500");
  CHECK(readError(with("yaw_rate_deg", "0.5")) ==
        "manifest.json: /simulator/yaw_rate_deg: expected a number from 1 to 3600 deg/s, got 0.5");
}

TEST_CASE("the simulator refuses a config outside the ranges before building anything",
          "[sim][config]") {
  SimulatorConfig c;
  CHECK(simulatorError(c) == "built");
  c.collision.contact_margin = -1;
  CHECK(simulatorError(c) ==
        "simulator: contact_margin: expected a number from 0 to 1 metres, got -1");
  c = {};
  c.collision.hull_margin = 0.5;
  CHECK(simulatorError(c) ==
        "simulator: hull_margin: expected a number from 0 to 0.1 metres, got 0.5");
  c = {};
  c.occupancy.threads = 0;
  CHECK(simulatorError(c) == "simulator: threads: expected a number from 1 to 64 threads, got 0");
  c = {};
  c.yaw_rate_deg = 1e9;
  CHECK(simulatorError(c) ==
        "simulator: yaw_rate_deg: expected a number from 1 to 3600 deg/s, got 1e+09");
  // The depth camera by the camera's own rules, at construction rather than at the first frame.
  c = {};
  c.camera.fov_deg = 0;
  CHECK(simulatorError(c).find("fov") != std::string::npos);
  // A collision world built alone keeps the same ranges.
  CollisionConfig bad;
  bad.uav_radius = 0;
  CHECK_THROWS_WITH(CollisionWorld(fsd::test::testCity(), bad),
                    "collision: uav_radius: expected a number from 0.01 to 10 metres, got 0");
}
