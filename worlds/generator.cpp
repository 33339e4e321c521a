#include "worlds/generator.h"

#include <algorithm>
#include <cstdio>

#include "core/config_range.h"
#include "core/error.h"
#include "core/text.h"
#include "worlds/detail/generator_city.h"
#include "worlds/detail/generator_styles.h"

namespace fsd::worlds {
namespace {

std::string number(double v) {
  return format("%g", v);
}

void checkRange(const char* field, double v, double lo, double hi, const char* unit) {
  if (const auto p = rangeProblem(field, v, lo, hi, unit)) throwRangeProblem("generator", *p);
}

}  // namespace

void validateGeneratorConfig(const GeneratorConfig& c) {
  checkRange("size", c.size_m, 100, 3000, "metres");
  checkRange("margin", c.margin_m, 0.5, 10, "metres");
  checkRange("street_min", c.street_min_m, 12, 40, "metres");
}

Footprint streetFootprint(const Street& s) {
  const Vec2 along = s.to - s.from;
  const double len = norm(along);
  const Vec2 d = len > 0 ? (1.0 / len) * along : Vec2{1, 0};
  const Vec2 n = (s.width / 2) * Vec2{-d.y, d.x};
  FootprintPart p;
  p.polygon = {s.from - n, s.to - n, s.to + n, s.from + n};  // counter-clockwise
  Footprint f;
  f.parts.push_back(p);
  return f;
}

World generateWorld(const GeneratorConfig& config) {
  validateGeneratorConfig(config);
  gen::City city(config);
  switch (config.style) {
    case Style::Downtown: gen::buildDowntown(city); break;
    case Style::Industrial: gen::buildIndustrial(city); break;
    case Style::Park: gen::buildPark(city); break;
    case Style::Village: gen::buildVillage(city); break;
    case Style::Harbor: gen::buildHarbor(city); break;
  }
  if (city.landmarkCount() < 8) {
    // Every style leaves room for 8 landmarks down to the smallest size; this is a bug guard.
    throw Error("generator: could place only " + std::to_string(city.landmarkCount()) +
                " of the 8 landmarks a city needs (style " + std::string(toString(config.style)) +
                ", seed " + std::to_string(config.seed) + ", size " + number(config.size_m) + ")");
  }

  World w;
  w.name = std::string(toString(config.style)) + " city, seed " + std::to_string(config.seed) +
           ", " + number(config.size_m) + " m";
  w.seed = config.seed;
  w.style = config.style;
  w.streets = city.streets();
  w.buildings = std::move(city.buildings());
  double tallest = 0;
  for (std::size_t i = 0; i < w.buildings.size(); ++i) {
    char id[32];
    std::snprintf(id, sizeof id, "b%04zu", i + 1);
    w.buildings[i].id = id;
    tallest = std::max(tallest, w.buildings[i].height);
  }
  const double h = config.size_m / 2;
  w.bounds = {{-h, -h, 0}, {h, h, std::max(150.0, std::ceil(tallest + 50))}};
  w.bounds_given = true;
  return w;
}

}  // namespace fsd::worlds
