// The world model: a city of buildings on the ground plane z = 0, in the ENU frame (DESIGN.md).
// This is what collision, occupancy, rendering and instructions all start from; its file is
// `fsdvln.world/1` (worlds/world_json.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/extras.h"
#include "worlds/vec.h"
#include "worlds/words.h"

namespace fsd::worlds {

inline constexpr const char* kWorldSchema = "fsdvln.world/1";
// A contact with the ground names this instead of a building id, so no building may use it.
inline constexpr const char* kGroundId = "ground";
inline constexpr const char* kLandmarkTag = "landmark";

// What a world may hold (docs/formats.md, "World limits", has the reasons). Far beyond every city
// the generator makes (3 km, 8,300 buildings, the largest 67 m wide and 170 m tall), and small
// enough that what is built from a world stays bounded: collision and occupancy keep coordinates
// as floats (2 mm apart at 16 km, 0.25 m at 3,000 km), the default 1 m octree reaches 32.7 km
// from the origin, and one building's surfaces at 1 m fit the octree's voxel budget.
// Every footprint and street end, and the bounds on every axis, lie within this of the origin.
inline constexpr double kMaxWorldCoordinate = 16000;
// A building's width, depth and height, and a street's width, in metres.
inline constexpr double kMaxBuildingLength = 2000;
inline constexpr std::size_t kMaxBuildings = 100000;

struct Building {
  std::string id;
  Shape shape = Shape::Box;
  Vec2 center;         // footprint centre, metres
  Vec2 size;           // [w, d] along the footprint's own axes; a round shape's diameter twice
  double height = 0;   // total height, roof and crown included
  double yaw_deg = 0;  // turns the footprint counter-clockwise about its centre
  Rgb rgb;             // always set: from the file, or from `color`
  Color color = Color::Grey;  // always set: from the file, or the nearest to `rgb`
  Windows windows = Windows::None;
  std::optional<Roof> roof;  // the shape's default when the file names none; none for a tree
  std::vector<std::string> tags;
  std::string name;

  // Shape parameters, read only for the shapes that use them (defaults in DESIGN.md/README).
  int tiers = 3;           // tiered, pagoda: number of tiers (>= 2)
  double taper = 0.75;     // tiered, pagoda: each tier's footprint scale against the one below
  Vec2 cut{0.5, 0.5};      // lshape: the removed +x+y corner as fractions of w and d
  double roof_height = 0;  // house (pitched roof) and spire roofs: resolved at load

  Extras extras;

  bool hasTag(const std::string& tag) const;
  bool isLandmark() const { return hasTag(kLandmarkTag); }
};

struct Street {
  Vec2 from, to;
  double width = 12;
  Extras extras;
};

struct Bounds {
  Vec3 min, max;
};

struct World {
  std::string name;
  std::optional<std::uint64_t> seed;
  std::optional<Style> style;
  Bounds bounds;              // always set: from the file, or the default of DESIGN.md
  bool bounds_given = false;  // written back only when the file had it
  std::vector<Building> buildings;
  std::vector<Street> streets;
  Extras extras;

  const Building* find(const std::string& id) const;
};

// The default bounds of DESIGN.md: the buildings' xy extent plus 100 m (cut at
// kMaxWorldCoordinate), z from 0 to max(150, tallest + 50). An empty world gets [-100, 100]^2 x
// [0, 150].
Bounds defaultBounds(const std::vector<Building>& buildings);

// Shape parameters that a file may leave out, as the loader fills them in.
double defaultRoofHeight(const Building& b);

}  // namespace fsd::worlds
