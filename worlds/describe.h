// Buildings in words: the phrases instructions, `world info` and people use to pick a building
// out, e.g. "the tall grey pagoda-shaped building with louvered windows". The phrase table is
// documented in the README.
#pragma once

#include <string>

#include "worlds/world.h"

namespace fsd::worlds {

enum class HeightClass { Low, Mid, Tall, VeryTall };

// Low < 15 m <= mid < 40 m <= tall < 80 m <= very tall.
HeightClass heightClass(double height_m);
// "low", "" (mid is not said), "tall", "very tall".
std::string heightWord(HeightClass c);
// The noun phrase of the shape: "building", "cylindrical tower", "pagoda-shaped building",
// "house", "tree"; a name or tag such as chimney, tank, tower, crane or lighthouse wins.
std::string shapeNoun(const Building& b);
// "with many black windows", "with louvered windows", "" for none, ...
std::string windowsPhrase(Windows w);
// The whole phrase, with the article: "the tall grey pagoda-shaped building with louvered windows".
std::string describe(const Building& b);

}  // namespace fsd::worlds
