// The one geometry of a building that collision (sim/ Bullet), occupancy (sim/ OctoMap),
// clearance and rendering (render/) all use: every building decomposes into primitives — an
// oriented box, a Z-cylinder, a sphere, or a convex frustum (rectangular or round, a cone or a
// ridge when its top shrinks to a point or a line) — in world coordinates, with exact
// point-distance, point-inside and ray-intersection queries.
#pragma once

#include <optional>
#include <vector>

#include "worlds/vec.h"

namespace fsd::worlds {

struct Building;
struct World;

enum class PrimitiveKind { Box, Cylinder, Sphere, Frustum };
// What part of a building a primitive is: the renderer draws windows on bodies only and gives
// roofs, trunks and crowns their own look.
enum class PrimitiveRole { Body, Roof, Trunk, Crown };

struct Primitive {
  PrimitiveKind kind = PrimitiveKind::Box;
  PrimitiveRole role = PrimitiveRole::Body;
  int building = -1;  // index into World::buildings

  // Box: the centre. Cylinder: the middle of its axis. Sphere: the centre.
  // Frustum: the centre of its bottom face.
  Vec3 center;
  double yaw = 0;      // radians, counter-clockwise about +z (Box, rectangular Frustum)
  Vec3 half;           // Box: half extents along its own axes
  double radius = 0;   // Cylinder, Sphere
  double half_height = 0;  // Cylinder

  // Frustum: bottom face at center.z, top face at center.z + height.
  bool round = false;      // round: circular sections; else rectangles turned by yaw
  double height = 0;
  Vec2 bottom_half;        // rectangular: half extents of the bottom face (x along own axis)
  Vec2 top_half;           // rectangular: of the top face; zero in one axis gives a ridge
  double bottom_radius = 0;  // round
  double top_radius = 0;     // round: zero gives a cone
};

struct Aabb {
  Vec3 min, max;
};

// The primitives of one building (`index` is stored in each) and of a whole world, in building
// order. Their union is the building; nothing of it sticks out of its footprint or its height.
std::vector<Primitive> decompose(const Building& building, int index);
std::vector<Primitive> decompose(const World& world);

// Exact signed distance from q to the primitive's surface: negative inside.
double signedDistance(const Primitive& p, Vec3 q);
// Exact distance from q to the primitive (0 inside).
double distance(const Primitive& p, Vec3 q);
bool contains(const Primitive& p, Vec3 q);
// The smallest t in [0, t_max] with origin + t * dir on or inside the primitive (0 when the
// origin is inside); `dir` need not be unit length, t is in units of |dir|.
std::optional<double> intersectRay(const Primitive& p, Vec3 origin, Vec3 dir, double t_max);
Aabb boundsOf(const Primitive& p);

// The corners of a box or rectangular frustum, or `segments` points on each circle of a
// cylinder or round frustum (for convex hulls and tessellation). Empty for a sphere.
std::vector<Vec3> hullPoints(const Primitive& p, int segments = 24);

}  // namespace fsd::worlds
