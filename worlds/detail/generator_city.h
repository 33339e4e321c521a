// Internal to the city generator (worlds/generator*.cpp), not a public header: the city being
// built, with the placer that keeps footprints clear of each other, of the streets and of open
// ground through spatial grids, and the seeded random source every recipe draws from.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "core/random.h"
#include "worlds/detail/footprint_grid.h"
#include "worlds/footprint.h"
#include "worlds/generator.h"
#include "worlds/world.h"

namespace fsd::worlds::gen {

// Every draw comes from the raw 64-bit output of mt19937_64 through our own conversions, so that
// a seed gives the same city with every standard library.
using fsd::Rng;

struct Rect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double width() const { return x1 - x0; }
  double depth() const { return y1 - y0; }
  Vec2 center() const { return {(x0 + x1) / 2, (y0 + y1) / 2}; }
};

// The footprint grown by `m` on every side (a superset of the points within m of it).
Footprint inflate(const Footprint& f, double m);
Footprint rectFootprint(const Rect& r);
Footprint circleFootprint(Vec2 c, double radius);

// The city being built: streets, open ground kept free, and the buildings placed so far.
class City {
 public:
  explicit City(const GeneratorConfig& config);

  const GeneratorConfig& config() const { return config_; }
  Style style() const { return config_.style; }
  double half() const { return half_; }
  double margin() const { return config_.margin_m; }
  double streetMin() const { return config_.street_min_m; }
  Rng& rng() { return rng_; }

  void addStreet(Vec2 from, Vec2 to, double width);
  // Ground no building may take (lawns, water); the margin applies to it as to streets.
  void keepOpen(const Footprint& f);
  // Rounds the building to the file's precision, then adds it when its footprint grown by the
  // margin touches no building, street or open ground and lies inside the city. Returns whether
  // it was added.
  bool place(Building b);
  // The same for a landmark: tags it and refuses a description another landmark already has.
  bool placeLandmark(Building b);
  std::size_t landmarkCount() const { return landmarkPhrases_.size(); }
  bool isLandmarkPhraseFree(const Building& b) const;
  // Whether no building stands on this ground (streets and open ground not considered).
  bool isFree(const Footprint& f) const { return !taken_.overlapsAny(f); }

  const std::vector<Street>& streets() const { return streets_; }
  std::vector<Building>& buildings() { return buildings_; }

 private:
  bool fits(const Building& b) const;
  GeneratorConfig config_;
  double half_;
  Rng rng_;
  std::vector<Street> streets_;
  std::vector<Building> buildings_;
  detail::FootprintGrid open_;
  detail::FootprintGrid taken_;
  std::set<std::string> landmarkPhrases_;
};

}  // namespace fsd::worlds::gen
