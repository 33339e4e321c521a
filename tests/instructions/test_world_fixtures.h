// Small generated cities shared by the instructions tests: 300 m across, so that a simulator
// builds in a fraction of a second, saved once per test run to temporary world files.
#pragma once

#include <filesystem>
#include <string>
#include <unistd.h>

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
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("fsdvln-instr-worlds-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / (std::string(worlds::toString(style)) + ".json");
  if (!fs::exists(file)) worlds::saveWorld(smallCity(style), file.string());
  return file.string();
}

inline std::string sourcePathOf(const std::string& rel) { return std::string(FSDVLN_SOURCE_DIR) + "/" + rel; }

inline std::string tempDir(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("fsdvln-instr-" + std::to_string(getpid()) + "-" + name);
  fs::remove_all(dir);
  return dir.string();
}

}  // namespace fsd::test
