// The Bullet collision world: a static object per worlds/ primitive (boxes, Z-cylinders,
// spheres, convex hulls for frustums and cones) and the ground plane z = 0, against which a UAV
// sphere is swept. Bullet stays behind this interface (pimpl) so that users never see it.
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

struct CollisionConfig {
  double uav_radius = 0.5;
  // A blocked move stops this far before the contact, so that the UAV never rests touching.
  double contact_margin = 0.05;
  // Bullet's margin around convex hulls (frustums, cones); boxes, cylinders and spheres are
  // exact. Hulls grow by it, so a sweep errs on the side of a contact.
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

  // The UAV sphere at p overlaps something (a building or the ground): the deepest contact.
  std::optional<Contact> overlap(worlds::Vec3 p) const;
  // Sweeps the UAV sphere from `from` to `to`: free, or blocked with the safe fraction and the
  // contact. A start that already overlaps is blocked at fraction 0. Not thread-safe (Bullet's
  // queries use the world's scratch state).
  MoveCheck checkMove(worlds::Vec3 from, worlds::Vec3 to) const;

 private:
  struct Impl;
  Config config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fsd::sim
