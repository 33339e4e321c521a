// A building's footprint on the ground: the union of convex parts (rotated rectangles and
// circles). Validation uses it to refuse overlapping buildings and buildings outside the bounds;
// the generator uses it to place buildings.
#pragma once

#include <vector>

#include "worlds/vec.h"

namespace fsd::worlds {

struct Building;

struct FootprintPart {
  bool circle = false;
  Vec2 center;                // circle centre
  double radius = 0;          // circle radius
  std::vector<Vec2> polygon;  // convex, counter-clockwise, when not a circle
};

struct Footprint {
  std::vector<FootprintPart> parts;
};

struct Extent2 {
  Vec2 min, max;
};

Footprint footprintOf(const Building& b);
Extent2 extentOf(const Footprint& f);
// True when the interiors of two footprints overlap by more than `tolerance` metres (touching
// edges do not count).
bool footprintsOverlap(const Footprint& a, const Footprint& b, double tolerance = 1e-6);

}  // namespace fsd::worlds
