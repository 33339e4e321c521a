// The fuzz cross-check of collisions and depth (issue 17, "Cross-checks"): random moves through a
// world, half of them aimed to end within a few metres of a surface, each checked by the
// simulator (Bullet's swept sphere, the OctoMap depth) and against the exact geometry of
// worlds/geometry.h. A move Bullet calls free must keep the UAV radius from every primitive and
// the ground all along; a move it blocks must touch something where it stops, at a contact
// point on the surface it names; a depth image must agree pixel by pixel with the exact
// ray-primitive distance within a voxel. Each disagreement is one line with the geometry, enough
// to reproduce it. The tolerances and their reasons: docs/internals/crosscheck.md. No GL.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config_range.h"
#include "sim/collision_world.h"
#include "worlds/camera.h"
#include "worlds/geometry.h"

namespace fsd::sim {

class Simulator;

// Bullet's own shape model, which the move checks allow for (see toleranceOf): boxes and
// cylinders keep Bullet's default convex margin inside their extents, so their edges and corners
// are rounded by it; round frustums and cones are hulls of worlds::hullPoints' default 24 points
// per circle, polygons inscribed in the exact circles.
inline constexpr double kBulletConvexMargin = 0.04;  // CONVEX_DISTANCE_MARGIN
inline constexpr int kBulletHullSegments = 24;

struct FuzzConfig {
  long long moves = 2000;
  std::uint64_t seed = 0;
  // The share of moves aimed to end near a surface: the sphere's gap to a primitive's surface at
  // the end drawn uniformly in [-radius, near_m] (so some end touching, and must be blocked).
  double near_fraction = 0.5;
  double near_m = 2;
  // A depth image after every depth_every-th move (0: none), at the pose the move reached, the
  // move's heading, a pitch drawn in [depth_pitch_min_deg, depth_pitch_max_deg] (replacing the
  // camera's), the camera's size, FOV and max_range.
  int depth_every = 10;
  worlds::CameraConfig depth_camera{32, 32};
  double depth_pitch_min_deg = -60;
  double depth_pitch_max_deg = 10;
  // Moves: the slack of the comparisons themselves, on top of Bullet's shape model when
  // bullet_allowances is on (toleranceOf): Bullet works in floats (3e-5 m at 300 m from the
  // origin), segmentClearance's search is exact to 1e-4 m; beyond the shape model the shipped
  // worlds show at most 1 mm (a blocked stop 0.011 m from a hull with its 0.01 m margin).
  double move_tol_m = 2e-3;
  bool bullet_allowances = true;
  // Depth: a pixel may be off by one voxel along the optical axis, divided by the cosine of the
  // ray's incidence on the exact surface it hits. Grazing rays are held only to "not deeper
  // than exact + a voxel" (a phantom hit in front is allowed, a leak through is not): those
  // meeting their surface more obliquely than depth_grazing_deg, and those running alongside a
  // surface they miss, within a voxel of it for more than depth_graze_run_voxels voxels. A
  // grazing ray that only clips the primitive it hits (an edge or a corner: no deeper inside it
  // than depth_clip_m, float rounding in OctoMap's walk) may also miss it.
  double depth_grazing_deg = 80;
  double depth_graze_run_voxels = 4;
  double depth_clip_m = 1e-3;
  // Disagreements kept in the report (all are counted).
  int max_reported = 200;
};

// The first value outside its range, or nullopt; CrossCheck and fuzzWorld refuse such a config:
// moves 0-1e9, near_fraction 0-1, near_m 0-100 m, depth_every 0-1e6 moves, the depth pitches
// -90-90 deg, move_tol_m 0-1 m, depth_grazing_deg 0-90 deg, depth_graze_run_voxels 0-1000,
// depth_clip_m 0-1 m, max_reported 0-1e9. The depth camera has the camera's rules
// (worlds::Camera), checked when an image is cast.
std::optional<RangeProblem> findProblem(const FuzzConfig& config);

struct FuzzDisagreement {
  // "free_too_close": a free move passes within the radius of a primitive or the ground;
  // "flown_too_close": the same for the part a blocked move flies; "blocked_no_touch": the
  // sphere where a blocked move stops touches nothing; "contact_off_surface": the contact point
  // is not on the surface of what it names (a building's primitive, or z = 0 for "ground");
  // "contact_off_sphere": it is not a radius from the sphere's centre where the move stopped;
  // "depth": pixels of a depth image off the exact distance (one line per image, its worst).
  std::string kind;
  std::string what;  // one line: the move or pose, what was found, the primitive, distances
};

struct FuzzReport {
  long long moves = 0, free = 0, blocked = 0;
  long long near = 0;              // moves ending with the sphere's gap to a building <= near_m
  long long images = 0;            // depth images compared
  long long rays = 0;              // pixels compared
  long long grazing = 0;           // grazing pixels, held to the one-sided rule only
  long long depth_pixels_off = 0;  // pixels in disagreement, over all images
  double max_depth_error_m = 0;    // over the compared pixels, along the optical axis
  // Over free moves (and the flown part of blocked ones): the least exact clearance minus the
  // radius (ground included); over blocked moves, the largest at the stop (ground included).
  // +infinity and -infinity before any such move.
  double min_free_gap_m = std::numeric_limits<double>::infinity();
  double max_blocked_gap_m = -std::numeric_limits<double>::infinity();
  long long disagreement_count = 0;          // all of them; the first max_reported are kept below
  std::map<std::string, long long> by_kind;  // all of them, by kind
  std::vector<FuzzDisagreement> disagreements;
  double wall_time_s = 0;  // of fuzzWorld
};

// One cross-checker: the simulator's queries on one side, the exact geometry (the simulator's
// own primitives, or others given to test the checker) on the other. Not thread-safe (Bullet).
class CrossCheck {
 public:
  CrossCheck(const Simulator& sim, const FuzzConfig& config);
  // Checks against `exact` instead of the simulator's primitives (building indices into the
  // simulator's world): a wrong geometry must give disagreements.
  CrossCheck(const Simulator& sim, std::vector<worlds::Primitive> exact, const FuzzConfig& config);
  ~CrossCheck();
  CrossCheck(const CrossCheck&) = delete;
  CrossCheck& operator=(const CrossCheck&) = delete;

  // Runs Simulator::checkMove(from, to) and checks its answer; counts and disagreements go into
  // `report`. Returns the simulator's answer.
  MoveCheck move(worlds::Vec3 from, worlds::Vec3 to, FuzzReport& report) const;
  // Casts a depth image at `pose` with `camera` and compares every pixel.
  void depth(const worlds::Pose& pose, const worlds::CameraConfig& camera,
             FuzzReport& report) const;

  // The allowance of the move checks for one primitive, in metres: move_tol_m, plus with
  // bullet_allowances (the most Bullet's shape lies inside the exact one or outside it):
  //   box, cylinder    (sqrt(3) - 1) x kBulletConvexMargin inside, at a corner (0.029 m);
  //   rect. frustum    the hull margin outside;
  //   round frustum    the larger of the 24-gon's sagitta inside, the larger radius x
  //                    (1 - cos(pi / 24)), and the hull margin outside;
  //   sphere           nothing.
  double toleranceOf(const worlds::Primitive& p) const;
  const std::vector<worlds::Primitive>& exact() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The fuzz of issue 17 over the simulator's world: config.moves moves from config.seed (the same
// seed gives the same report, wall_time_s aside). `progress(done, total)` is called now and then
// and after the last move.
FuzzReport fuzzWorld(const Simulator& sim, const FuzzConfig& config,
                     const std::function<void(long long done, long long total)>& progress = {});
// The same against other primitives (see CrossCheck): the fuzz's targets come from them too.
FuzzReport fuzzWorld(const Simulator& sim, std::vector<worlds::Primitive> exact,
                     const FuzzConfig& config,
                     const std::function<void(long long done, long long total)>& progress = {});

// A few lines: the counts, the extremes, the disagreements by kind, then up to `lines` of them.
std::string fuzzReportText(const FuzzReport& report, int lines = 20);

}  // namespace fsd::sim
