// Small worlds written inline for the simulator tests.
#pragma once

#include <string>

#include "worlds/world_json.h"

namespace fsd::test {

inline worlds::World worldOf(const std::string& buildings) {
  return worlds::parseWorld(R"({"schema": "fsdvln.world/1", "buildings": [)" + buildings + "]}",
                            "inline.json");
}

// A 0.3 m thick wall across x = 10..10.3, a 20 m box at x 40..60, a thin 1 m tower at (0, 40).
inline worlds::World testCity() {
  return worldOf(
      R"({"id": "wall", "shape": "box", "center": [10.15, 0], "size": [0.3, 20], "height": 30},)"
      R"({"id": "block", "shape": "box", "center": [50, 0], "size": [20, 20], "height": 20},)"
      R"({"id": "tower", "shape": "cylinder", "center": [0, 40], "size": [1, 1], "height": 60})");
}

}  // namespace fsd::test
