// Small generated cities shared by the instructions tests: 300 m across, so that a simulator
// builds in a fraction of a second, saved once per test run to temporary world files.
#pragma once

#include <filesystem>
#include <string>

#include "support/support.h"
#include "worlds/generator.h"
#include "worlds/world_json.h"

namespace fsd::test {

inline worlds::World smallCity(worlds::Style style, std::uint64_t seed = 11) {
  worlds::GeneratorConfig c;
  c.style = style;
  c.seed = seed;
  c.size_m = 300;
  return worlds::generateWorld(c);
}

// The path of a world file holding smallCity(style), written on first use.
inline std::string smallCityFile(worlds::Style style) {
  static const TempDir dir("instr-worlds");
  const std::string file = dir / (std::string(worlds::toString(style)) + ".json");
  if (!std::filesystem::exists(file)) worlds::saveWorld(smallCity(style), file);
  return file;
}

}  // namespace fsd::test
