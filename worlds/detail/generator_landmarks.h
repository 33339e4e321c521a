// Internal to the city generator, not a public header: the landmarks instructions name, made in
// a style's shapes and colours and spread over the whole city.
#pragma once

#include <initializer_list>

#include "worlds/detail/generator_city.h"

namespace fsd::worlds::gen {

// Landmarks the style proposes at a point; `foot` is the largest footprint side to use.
using LandmarkMaker = Building (*)(City& city, Vec2 at, double foot);
// A landmark of the common shapes (box, cylinder, tiered, pagoda, lshape, dome), height in
// [hLo, hHi], with spires now and then.
Building genericLandmark(City& city, Vec2 at, double foot, std::initializer_list<Shape> shapes,
                         std::initializer_list<Color> colors,
                         std::initializer_list<Windows> windows, double hLo, double hHi);
// Spreads landmarks over the city: one per cell of a grid over the inner area, then more
// anywhere until there are at least 8.
void placeLandmarks(City& city, LandmarkMaker make);

}  // namespace fsd::worlds::gen
