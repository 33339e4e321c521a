// Internal to the city generator, not a public header: the style recipes, one per file
// (worlds/generator_<style>.cpp), each filling a City.
#pragma once

#include "worlds/detail/generator_city.h"

namespace fsd::worlds::gen {

void buildDowntown(City& city);
void buildIndustrial(City& city);
void buildPark(City& city);
void buildVillage(City& city);
void buildHarbor(City& city);

}  // namespace fsd::worlds::gen
