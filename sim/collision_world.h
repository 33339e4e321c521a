// The collision world: the UAV sphere swept against the exact worlds/ primitives (boxes,
// Z-cylinders, spheres, frustums and cones, the same geometry as clearance, occupancy and
// rendering) and the ground plane z = 0. Bullet's dynamic AABB tree (btDbvtBroadphase) over the
// primitives' bounds is the broad phase; the exact distance decides every contact (Bullet's own
// sweep, in floats, missed cylinders far from the origin). Bullet stays behind this interface
// (pimpl) so that users never see it.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config_range.h"
#include "sim/step_record.h"
#include "worlds/geometry.h"

namespace fsd::worlds {
struct World;
}

namespace fsd::sim {

// The result of a motion check, in the style of OMPL's checkMotion(s1, s2, lastValid): a blocked
// move reports how far it got and what it touched.
struct MoveCheck {
  bool free = true;
  double fraction = 1;             // of the segment that is safe to fly (margin already taken off)
  worlds::Vec3 reached;            // from + fraction * (to - from)
  std::optional<Contact> contact;  // set when blocked
};

// The sweep's resolution along a move, in metres (see CollisionWorld::checkMove).
inline constexpr double kSweepToleranceM = 1e-6;

struct CollisionConfig {
  double uav_radius = 0.5;
  // A blocked move stops this far before the contact, so that the UAV never rests touching.
  double contact_margin = 0.05;
  // Unused: it was Bullet's margin around the convex hulls of frustums and cones, which the
  // exact sweep no longer builds. Kept, and still range-checked, so that code and
  // configurations setting it keep working.
  double hull_margin = 0.01;
};

// The first value outside its range, or nullopt; CollisionWorld refuses such a config. Ranges:
// uav_radius 0.01-10 m (a UAV wider than the 12 m narrowest street cannot fly a city),
// contact_margin 0-1 m and hull_margin 0-0.1 m (a negative margin would let a blocked move end
// inside the building; a large one stops moves far from what they hit).
std::optional<RangeProblem> findProblem(const CollisionConfig& config);

class CollisionWorld {
 public:
  using Config = CollisionConfig;

  CollisionWorld(const worlds::World& world, Config config = {});
  CollisionWorld(const worlds::World& world, const std::vector<worlds::Primitive>& primitives,
                 Config config = {});
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  const Config& config() const { return config_; }

  // The UAV sphere at p overlaps something (a building or the ground: the exact distance from p
  // below the radius): the deepest contact, at the nearest point of what it overlaps.
  std::optional<Contact> overlap(worlds::Vec3 p) const;
  // Sweeps the UAV sphere from `from` to `to`: free, or blocked with the safe fraction and the
  // contact. A start that already overlaps is blocked at fraction 0. Exact against the
  // primitives to kSweepToleranceM: a free move keeps the radius minus half of it from every
  // primitive all along (and the radius from the ground); a blocked one's contact is within it
  // of the first point of the segment where the sphere touches, at the primitive's nearest
  // point, the normal from there to the sphere's centre. Not thread-safe (Bullet's queries and
  // the candidate list use the world's scratch state).
  MoveCheck checkMove(worlds::Vec3 from, worlds::Vec3 to) const;

 private:
  struct Impl;
  Config config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fsd::sim
