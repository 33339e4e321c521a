// Internal to the city generator, not a public header: the building makers the style recipes
// share.
#pragma once

#include "worlds/detail/generator_city.h"

namespace fsd::worlds::gen {

// All sizes in metres.
Building makeBox(Vec2 c, double w, double d, double h, double yaw_deg = 0);
Building makeRound(Shape shape, Vec2 c, double diameter, double h);
void paint(Building& b, Color c, Rng& rng);   // colour word and a slightly varied rgb of it
void addSpire(Building& b, double fraction);  // roof spire taking `fraction` of the height

}  // namespace fsd::worlds::gen
