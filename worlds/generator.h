// The procedural city generator: a square city of one style (downtown, industrial, park, village,
// harbor) from a seed, with streets to fly along, footprints clear of each other and of the
// streets, and landmark-tagged buildings spread over it for instructions to name.
#pragma once

#include <cstdint>

#include "worlds/footprint.h"
#include "worlds/world.h"

namespace fsd::worlds {

struct GeneratorConfig {
  Style style = Style::Downtown;
  std::uint64_t seed = 0;
  double size_m = 600;       // the city is size_m x size_m, centred on the origin
  double margin_m = 2;       // least gap between two buildings, and between a building and a street
  double street_min_m = 12;  // narrowest street (wide enough to fly along at low altitude)
};

// Throws fsd::Error naming the bad field: size from 100 to 3000 m, margin from 0.5 to 10 m,
// street_min from 12 to 40 m.
void validateGeneratorConfig(const GeneratorConfig& config);

// The same config gives the same world, down to the bytes of worldToJson. The world carries its
// name, seed, style, bounds (the city's extent, written to the file) and ids "b0001", "b0002"...
World generateWorld(const GeneratorConfig& config);

// The ground a street covers: the rectangle along from -> to, `width` across, no end caps.
Footprint streetFootprint(const Street& street);

}  // namespace fsd::worlds
