// World files written inline for the world tests, and the loader's error for one.
#pragma once

#include <catch2/catch.hpp>
#include <string>

#include "core/error.h"
#include "worlds/world_json.h"

namespace fsd::test {

// A world file holding `buildings` (objects, comma-separated) and `extra` top-level fields
// (each ending in ", ").
inline std::string worldWith(const std::string& buildings, const std::string& extra = "") {
  return R"({"schema": "fsdvln.world/1", )" + extra + R"("buildings": [)" + buildings + "]}";
}

// Runs the loader and returns its error message; fails the test when it accepts the text.
inline std::string errorOf(const std::string& text) {
  try {
    worlds::parseWorld(text, "w.json");
  } catch (const Error& e) {
    return e.what();
  }
  FAIL("the loader accepted: " << text);
  return "";
}

}  // namespace fsd::test
