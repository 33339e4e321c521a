// A world in brief, as `fsdvln world info` shows it: counts per shape, bounds, landmarks with
// their descriptions.
#pragma once

#include <string>

#include "worlds/world.h"

namespace fsd::worlds {

// Human-readable summary, several lines, each ending in a newline.
std::string worldInfoText(const World& world, const std::string& file);
// `fsdvln.world_info/1` JSON, one object, ending in a newline.
std::string worldInfoJson(const World& world, const std::string& file);

}  // namespace fsd::worlds
