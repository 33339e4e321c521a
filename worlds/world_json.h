// `fsdvln.world/1` files: reading with validation, writing, and the semantic checks that every
// world passes (the one place that decides what a valid world is).
#pragma once

#include <string>

#include "worlds/world.h"

namespace fsd::worlds {

// Reads and validates a world file; throws fsd::Error with the one-line message of DESIGN.md.
// Unknown fields are kept and warned about through fsd::warn.
World loadWorld(const std::string& path);
// The same from text; `label` stands for the file in messages.
World parseWorld(const std::string& text, const std::string& label);

// Checks what a single field cannot: unique ids, footprints clear of each other, everything
// inside the bounds. `label` stands for the file in messages.
void validateWorld(const World& world, const std::string& label);

// The file's text: two-space indented, fields in a fixed order, unknown fields after the known
// ones, ending in a newline. The same world gives the same bytes.
std::string worldToJson(const World& world);
// Writes atomically (temporary name, then rename).
void saveWorld(const World& world, const std::string& path);

}  // namespace fsd::worlds
