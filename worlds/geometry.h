// The one geometry of a building that collision (sim/ Bullet), occupancy (sim/ OctoMap),
// clearance and rendering (render/) all use: every building decomposes into primitives — an
// oriented box, a Z-cylinder, a sphere, or a convex frustum (rectangular or round, a cone or a
// ridge when its top shrinks to a point or a line) — in world coordinates, with exact
// point-distance, point-inside and ray-intersection queries. The decomposition of each shape is
// documented in the README, "Geometry".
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
  double yaw = 0;          // radians, counter-clockwise about +z (Box, rectangular Frustum)
  Vec3 half;               // Box: half extents along its own axes
  double radius = 0;       // Cylinder, Sphere
  double half_height = 0;  // Cylinder

  // Frustum: bottom face at center.z, top face at center.z + height (> 0), both centred on the
  // same vertical axis.
  bool round = false;  // round: circular sections; else rectangles turned by yaw
  double height = 0;
  Vec2 bottom_half;          // rectangular: half extents of the bottom face (x along own axis)
  Vec2 top_half;             // rectangular: of the top face; zero in one axis gives a ridge,
                             // zero in both a pyramid's apex
  double bottom_radius = 0;  // round
  double top_radius = 0;     // round: zero gives a cone
};

struct Aabb {
  Vec3 min, max;
};

// Proportions of the decomposition that the file format does not carry (the README, "Geometry").
// Pagoda storey: body footprint = this x the storey's eaves (the roof's bottom face).
inline constexpr double kPagodaBodyScale = 0.8;
// Pagoda storey: the fraction of the storey's height taken by its flared roof.
inline constexpr double kPagodaRoofFraction = 0.4;
// Top pagoda storey: its roof's top face = this x its eaves (a short flat cap).
inline constexpr double kPagodaCapScale = 0.2;
// Tree trunk diameter: max(kTreeTrunkMin, kTreeTrunkFraction x crown diameter), at most the crown.
inline constexpr double kTreeTrunkMin = 0.3;
inline constexpr double kTreeTrunkFraction = 0.12;

// The primitives of one building (`index` is stored in each) and of a whole world, in building
// order. Their union is the building; nothing of it sticks out of its footprint or above its
// height (only a dome lower than its diameter has its sphere reach below the ground, where the
// ground hides it).
std::vector<Primitive> decompose(const Building& building, int index);
std::vector<Primitive> decompose(const World& world);

// The queries below allocate nothing (hullPoints excepted) and are safe to call from many
// threads at once.

// Exact Euclidean signed distance from q to the primitive's surface: negative inside.
double signedDistance(const Primitive& p, Vec3 q);
// Exact distance from q to the primitive (0 inside).
double distance(const Primitive& p, Vec3 q);
// True for points inside or on the surface.
bool contains(const Primitive& p, Vec3 q);
// The smallest t in [0, t_max] with origin + t * dir on or inside the primitive (0 when the
// origin is inside); `dir` need not be unit length, t is in units of |dir|. A zero `dir` hits
// only when the origin is inside.
std::optional<double> intersectRay(const Primitive& p, Vec3 origin, Vec3 dir, double t_max);
Aabb boundsOf(const Primitive& p);
// The union of the bounds of several primitives; an empty list gives min > max (infinities).
Aabb boundsOf(const std::vector<Primitive>& primitives);

// The corners of a box or rectangular frustum, or `segments` points on each circle of a
// cylinder or round frustum (for convex hulls and tessellation). Empty for a sphere.
// Order: the bottom ring first, then the top ring, each counter-clockwise seen from above,
// starting at the own +x axis (box and rectangular frustum: (+x,+y), (-x,+y), (-x,-y), (+x,-y)
// in own axes, so 8 points even when a top corner coincides with another; a cone gives its apex
// once, as the last point).
std::vector<Vec3> hullPoints(const Primitive& p, int segments = 24);

// "box", "cylinder", "sphere", "frustum"; "body", "roof", "trunk", "crown" (for messages).
const char* toString(PrimitiveKind kind);
const char* toString(PrimitiveRole role);

}  // namespace fsd::worlds
