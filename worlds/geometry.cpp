#include "worlds/geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fsd::worlds {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A point in a primitive's own frame: origin at Primitive::center, turned by -yaw.
Vec3 toLocal(const Primitive& p, Vec3 q) {
  const Vec3 d = q - p.center;
  if (p.yaw == 0) return d;
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  return {c * d.x + s * d.y, -s * d.x + c * d.y, d.z};
}

Vec3 dirToLocal(const Primitive& p, Vec3 d) {
  if (p.yaw == 0) return d;
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  return {c * d.x + s * d.y, -s * d.x + c * d.y, d.z};
}

double length2(double x, double y) {
  return std::sqrt(x * x + y * y);
}

// ---- box -------------------------------------------------------------------------------------

double boxSigned(const Primitive& p, Vec3 q) {
  const Vec3 l = toLocal(p, q);
  const double dx = std::abs(l.x) - p.half.x, dy = std::abs(l.y) - p.half.y,
               dz = std::abs(l.z) - p.half.z;
  const double ox = std::max(dx, 0.0), oy = std::max(dy, 0.0), oz = std::max(dz, 0.0);
  return std::sqrt(ox * ox + oy * oy + oz * oz) + std::min(std::max(dx, std::max(dy, dz)), 0.0);
}

bool boxContains(const Primitive& p, Vec3 q) {
  const Vec3 l = toLocal(p, q);
  return std::abs(l.x) <= p.half.x && std::abs(l.y) <= p.half.y && std::abs(l.z) <= p.half.z;
}

// Clips [t0, t1] to the slab lo <= o + t d <= hi; false when nothing is left.
bool clipSlab(double o, double d, double lo, double hi, double& t0, double& t1) {
  if (d == 0) return o >= lo && o <= hi;
  double a = (lo - o) / d, b = (hi - o) / d;
  if (a > b) std::swap(a, b);
  t0 = std::max(t0, a);
  t1 = std::min(t1, b);
  return t0 <= t1;
}

std::optional<double> boxRay(const Primitive& p, Vec3 o, Vec3 d, double t_max) {
  const Vec3 lo = toLocal(p, o), ld = dirToLocal(p, d);
  double t0 = 0, t1 = t_max;
  if (!clipSlab(lo.x, ld.x, -p.half.x, p.half.x, t0, t1)) return std::nullopt;
  if (!clipSlab(lo.y, ld.y, -p.half.y, p.half.y, t0, t1)) return std::nullopt;
  if (!clipSlab(lo.z, ld.z, -p.half.z, p.half.z, t0, t1)) return std::nullopt;
  return t0;
}

// ---- cylinder --------------------------------------------------------------------------------

double cylinderSigned(const Primitive& p, Vec3 q) {
  const Vec3 l = q - p.center;
  const double dr = length2(l.x, l.y) - p.radius, dz = std::abs(l.z) - p.half_height;
  return length2(std::max(dr, 0.0), std::max(dz, 0.0)) + std::min(std::max(dr, dz), 0.0);
}

bool cylinderContains(const Primitive& p, Vec3 q) {
  const Vec3 l = q - p.center;
  return std::abs(l.z) <= p.half_height && l.x * l.x + l.y * l.y <= p.radius * p.radius;
}

// The roots of a t^2 + b t + c = 0 in ascending order (count 0, 1 or 2), computed without
// cancellation, so a tiny `a` (a ray almost parallel to a cone's side) still gives an accurate
// near root c / q.
int solveQuadratic(double a, double b, double c, double roots[2]) {
  if (a == 0) {
    if (b == 0) return 0;
    roots[0] = -c / b;
    return 1;
  }
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return 0;
  const double qd = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  double r0 = qd / a, r1 = qd != 0 ? c / qd : r0;
  if (r0 > r1) std::swap(r0, r1);
  roots[0] = r0;
  roots[1] = r1;
  return 2;
}

// The first t in [t0, t1] with f(t) = a t^2 + b t + c <= 0, where {f <= 0} is known to be one
// interval inside [t0, t1] (a convex region crossed by a line).
std::optional<double> firstInside(double a, double b, double c, double t0, double t1) {
  if ((a * t0 + b) * t0 + c <= 0) return t0;
  double roots[2];
  const int n = solveQuadratic(a, b, c, roots);
  for (int i = 0; i < n; ++i) {
    if (roots[i] >= t0 && roots[i] <= t1) return roots[i];
  }
  return std::nullopt;
}

// Rays are solved with a unit direction: it keeps the quadratics well conditioned whatever the
// caller's scale. `dirLen` converts back.
std::optional<double> cylinderRay(const Primitive& p, Vec3 o, Vec3 u, double t_max) {
  const Vec3 l = o - p.center;
  double t0 = 0, t1 = t_max;
  if (!clipSlab(l.z, u.z, -p.half_height, p.half_height, t0, t1)) return std::nullopt;
  const double a = u.x * u.x + u.y * u.y;
  const double b = 2 * (l.x * u.x + l.y * u.y);
  const double c = l.x * l.x + l.y * l.y - p.radius * p.radius;
  return firstInside(a, b, c, t0, t1);
}

// ---- sphere ----------------------------------------------------------------------------------

double sphereSigned(const Primitive& p, Vec3 q) {
  return norm(q - p.center) - p.radius;
}

bool sphereContains(const Primitive& p, Vec3 q) {
  const Vec3 l = q - p.center;
  return dot(l, l) <= p.radius * p.radius;
}

std::optional<double> sphereRay(const Primitive& p, Vec3 o, Vec3 u, double t_max) {
  const Vec3 l = o - p.center;
  const double c = dot(l, l) - p.radius * p.radius;
  if (c <= 0) return 0.0;
  const double b = dot(l, u);
  if (b >= 0) return std::nullopt;  // outside and moving away
  const double disc = b * b - c;
  if (disc < 0) return std::nullopt;
  // -b > 0, so the nearer root c / (-b + sqrt(disc)) has no cancellation.
  const double t = c / (-b + std::sqrt(disc));
  if (t > t_max) return std::nullopt;
  return t;
}

// ---- rectangular frustum ---------------------------------------------------------------------
// Local frame: bottom face at z = 0, top at z = h. The solid is
//   0 <= z <= h,  |x| <= bx + kx z,  |y| <= by + ky z   (kx = (tx - bx) / h, ky likewise),
// the convex hull of the two rectangles. It is symmetric in x and y, so queries fold the point
// into the quadrant x, y >= 0, where only four faces can be the nearest: bottom, top, +x, +y.

struct RectFrustum {
  double bx, by, tx, ty, h, kx, ky;
  double nxLen, nyLen;  // lengths of the +x and +y side planes' normals (h, 0, -(tx - bx)) etc.
};

RectFrustum rectFrustum(const Primitive& p) {
  RectFrustum f;
  f.bx = p.bottom_half.x;
  f.by = p.bottom_half.y;
  f.tx = p.top_half.x;
  f.ty = p.top_half.y;
  f.h = p.height;
  f.kx = (f.tx - f.bx) / f.h;
  f.ky = (f.ty - f.by) / f.h;
  f.nxLen = length2(f.h, f.tx - f.bx);
  f.nyLen = length2(f.h, f.ty - f.by);
  return f;
}

bool rectInside(const RectFrustum& f, Vec3 l) {
  return l.z >= 0 && l.z <= f.h && std::abs(l.x) <= f.bx + f.kx * l.z &&
         std::abs(l.y) <= f.by + f.ky * l.z;
}

double segmentDistance2(Vec3 q, Vec3 a, Vec3 b) {
  const Vec3 ab = b - a;
  const double l2 = dot(ab, ab);
  const double t = l2 > 0 ? std::clamp(dot(q - a, ab) / l2, 0.0, 1.0) : 0.0;
  const Vec3 e = q - (a + t * ab);
  return dot(e, e);
}

// Squared distance from q to the convex planar polygon v[0..3] (a corner may repeat, making a
// triangle) with unit normal n. The inside test does not depend on the winding.
double quadDistance2(Vec3 q, const Vec3 v[4], Vec3 n) {
  bool pos = false, neg = false;
  for (int i = 0; i < 4; ++i) {
    const Vec3 a = v[i], b = v[(i + 1) % 4];
    const double s = dot(cross(b - a, q - a), n);
    if (s > 0) pos = true;
    if (s < 0) neg = true;
  }
  if (!(pos && neg)) {
    const double d = dot(q - v[0], n);
    return d * d;
  }
  double best = kInf;
  for (int i = 0; i < 4; ++i) best = std::min(best, segmentDistance2(q, v[i], v[(i + 1) % 4]));
  return best;
}

double rectSigned(const Primitive& p, Vec3 q) {
  const RectFrustum f = rectFrustum(p);
  Vec3 l = toLocal(p, q);
  l.x = std::abs(l.x);
  l.y = std::abs(l.y);
  // Signed distances to the four face planes that can matter (unit normals).
  const double dBottom = -l.z, dTop = l.z - f.h;
  const double dx = (f.h * (l.x - f.bx) - (f.tx - f.bx) * l.z) / f.nxLen;
  const double dy = (f.h * (l.y - f.by) - (f.ty - f.by) * l.z) / f.nyLen;
  if (rectInside(f, l)) {
    // Inside a convex polyhedron the nearest surface point lies on the nearest face plane.
    return std::max(std::max(dBottom, dTop), std::max(dx, dy));
  }
  // Outside, the nearest point lies on a face whose plane has q on its outer side, so only
  // those faces are measured. A face shrunk to a segment or a point is covered by its
  // neighbours' edges (and its plane test would be wrong), so it is skipped.
  const double tiny = 1e-12 * (f.bx + f.by + f.tx + f.ty + f.h);
  double best = kInf;
  if (dBottom > 0 && f.bx > tiny && f.by > tiny) {
    const Vec3 v[4] = {{f.bx, f.by, 0}, {-f.bx, f.by, 0}, {-f.bx, -f.by, 0}, {f.bx, -f.by, 0}};
    best = std::min(best, quadDistance2(l, v, {0, 0, -1}));
  }
  if (dTop > 0 && f.tx > tiny && f.ty > tiny) {
    const Vec3 v[4] = {
        {f.tx, f.ty, f.h}, {-f.tx, f.ty, f.h}, {-f.tx, -f.ty, f.h}, {f.tx, -f.ty, f.h}};
    best = std::min(best, quadDistance2(l, v, {0, 0, 1}));
  }
  if (dx > 0 && (f.by > tiny || f.ty > tiny)) {
    const Vec3 v[4] = {{f.bx, -f.by, 0}, {f.bx, f.by, 0}, {f.tx, f.ty, f.h}, {f.tx, -f.ty, f.h}};
    const Vec3 n{f.h / f.nxLen, 0, -(f.tx - f.bx) / f.nxLen};
    best = std::min(best, quadDistance2(l, v, n));
  }
  if (dy > 0 && (f.bx > tiny || f.tx > tiny)) {
    const Vec3 v[4] = {{-f.bx, f.by, 0}, {f.bx, f.by, 0}, {f.tx, f.ty, f.h}, {-f.tx, f.ty, f.h}};
    const Vec3 n{0, f.h / f.nyLen, -(f.ty - f.by) / f.nyLen};
    best = std::min(best, quadDistance2(l, v, n));
  }
  // Only a point on the boundary itself (all plane distances <= 0 up to rounding) gets here
  // with nothing measured.
  return best == kInf ? 0.0 : std::sqrt(best);
}

bool rectContains(const Primitive& p, Vec3 q) {
  return rectInside(rectFrustum(p), toLocal(p, q));
}

// Clips [t0, t1] to the half-space n . (o + t d) <= rhs.
bool clipPlane(double no, double nd, double rhs, double& t0, double& t1) {
  const double num = rhs - no;
  if (nd == 0) return num >= 0;
  const double t = num / nd;
  if (nd < 0) {
    t0 = std::max(t0, t);
  } else {
    t1 = std::min(t1, t);
  }
  return t0 <= t1;
}

std::optional<double> rectRay(const Primitive& p, Vec3 o, Vec3 d, double t_max) {
  const RectFrustum f = rectFrustum(p);
  const Vec3 lo = toLocal(p, o), ld = dirToLocal(p, d);
  double t0 = 0, t1 = t_max;
  if (!clipSlab(lo.z, ld.z, 0, f.h, t0, t1)) return std::nullopt;
  // |x| <= bx + kx z as the two planes  x - kx z <= bx  and  -x - kx z <= bx.
  if (!clipPlane(lo.x - f.kx * lo.z, ld.x - f.kx * ld.z, f.bx, t0, t1)) return std::nullopt;
  if (!clipPlane(-lo.x - f.kx * lo.z, -ld.x - f.kx * ld.z, f.bx, t0, t1)) return std::nullopt;
  if (!clipPlane(lo.y - f.ky * lo.z, ld.y - f.ky * ld.z, f.by, t0, t1)) return std::nullopt;
  if (!clipPlane(-lo.y - f.ky * lo.z, -ld.y - f.ky * ld.z, f.by, t0, t1)) return std::nullopt;
  return t0;
}

// ---- round frustum ---------------------------------------------------------------------------
// By symmetry, the distance is the 2-D distance in the (rho, z) half-plane to the trapezoid
// (0,0) (R0,0) (R1,h) (0,h); its edge on the axis is never the nearest, so three segments do.

double segmentDistance2d(double px, double py, double ax, double ay, double bx, double by) {
  const double ex = bx - ax, ey = by - ay;
  const double l2 = ex * ex + ey * ey;
  const double t = l2 > 0 ? std::clamp(((px - ax) * ex + (py - ay) * ey) / l2, 0.0, 1.0) : 0.0;
  return length2(px - (ax + t * ex), py - (ay + t * ey));
}

bool roundInside(const Primitive& p, double rho, double z) {
  return z >= 0 && z <= p.height &&
         rho <= p.bottom_radius + (p.top_radius - p.bottom_radius) * (z / p.height);
}

double roundSigned(const Primitive& p, Vec3 q) {
  const Vec3 l = q - p.center;
  const double rho = length2(l.x, l.y), z = l.z;
  const double r0 = p.bottom_radius, r1 = p.top_radius, h = p.height;
  const double d =
      std::min({segmentDistance2d(rho, z, 0, 0, r0, 0), segmentDistance2d(rho, z, r0, 0, r1, h),
                segmentDistance2d(rho, z, r1, h, 0, h)});
  return roundInside(p, rho, z) ? -d : d;
}

bool roundContains(const Primitive& p, Vec3 q) {
  const Vec3 l = q - p.center;
  return roundInside(p, length2(l.x, l.y), l.z);
}

std::optional<double> roundRay(const Primitive& p, Vec3 o, Vec3 u, double t_max) {
  const Vec3 l = o - p.center;
  double t0 = 0, t1 = t_max;
  if (!clipSlab(l.z, u.z, 0, p.height, t0, t1)) return std::nullopt;
  // Within the slab the radius r(z) = r0 + k z is >= 0, so rho <= r(z) <=> rho^2 - r(z)^2 <= 0.
  const double k = (p.top_radius - p.bottom_radius) / p.height;
  const double r0 = p.bottom_radius + k * l.z, rk = k * u.z;
  const double a = u.x * u.x + u.y * u.y - rk * rk;
  const double b = 2 * (l.x * u.x + l.y * u.y - r0 * rk);
  const double c = l.x * l.x + l.y * l.y - r0 * r0;
  return firstInside(a, b, c, t0, t1);
}

Aabb rotatedRectBounds(const Primitive& p, Vec2 half, double z0, double z1) {
  const double c = std::abs(std::cos(p.yaw)), s = std::abs(std::sin(p.yaw));
  const double ex = c * half.x + s * half.y, ey = s * half.x + c * half.y;
  return {{p.center.x - ex, p.center.y - ey, z0}, {p.center.x + ex, p.center.y + ey, z1}};
}

}  // namespace

double signedDistance(const Primitive& p, Vec3 q) {
  switch (p.kind) {
    case PrimitiveKind::Box: return boxSigned(p, q);
    case PrimitiveKind::Cylinder: return cylinderSigned(p, q);
    case PrimitiveKind::Sphere: return sphereSigned(p, q);
    case PrimitiveKind::Frustum: return p.round ? roundSigned(p, q) : rectSigned(p, q);
  }
  return kInf;
}

double distance(const Primitive& p, Vec3 q) {
  return std::max(0.0, signedDistance(p, q));
}

bool contains(const Primitive& p, Vec3 q) {
  switch (p.kind) {
    case PrimitiveKind::Box: return boxContains(p, q);
    case PrimitiveKind::Cylinder: return cylinderContains(p, q);
    case PrimitiveKind::Sphere: return sphereContains(p, q);
    case PrimitiveKind::Frustum: return p.round ? roundContains(p, q) : rectContains(p, q);
  }
  return false;
}

std::optional<double> intersectRay(const Primitive& p, Vec3 origin, Vec3 dir, double t_max) {
  if (!(t_max >= 0)) return std::nullopt;
  const double len = norm(dir);
  if (len == 0) return contains(p, origin) ? std::optional<double>(0.0) : std::nullopt;
  // The planar solids clip with the caller's direction as it is; the quadric ones solve with a
  // unit direction (well-conditioned whatever the caller's scale) and convert t back.
  switch (p.kind) {
    case PrimitiveKind::Box: return boxRay(p, origin, dir, t_max);
    case PrimitiveKind::Frustum:
      if (!p.round) return rectRay(p, origin, dir, t_max);
      break;
    default: break;
  }
  const Vec3 u = (1.0 / len) * dir;
  const double tm = t_max * len;
  std::optional<double> t;
  switch (p.kind) {
    case PrimitiveKind::Cylinder: t = cylinderRay(p, origin, u, tm); break;
    case PrimitiveKind::Sphere: t = sphereRay(p, origin, u, tm); break;
    default: t = roundRay(p, origin, u, tm); break;
  }
  if (!t) return std::nullopt;
  return std::min(*t / len, t_max);
}

Aabb boundsOf(const Primitive& p) {
  const Vec3 c = p.center;
  switch (p.kind) {
    case PrimitiveKind::Box:
      return rotatedRectBounds(p, {p.half.x, p.half.y}, c.z - p.half.z, c.z + p.half.z);
    case PrimitiveKind::Cylinder:
      return {{c.x - p.radius, c.y - p.radius, c.z - p.half_height},
              {c.x + p.radius, c.y + p.radius, c.z + p.half_height}};
    case PrimitiveKind::Sphere:
      return {{c.x - p.radius, c.y - p.radius, c.z - p.radius},
              {c.x + p.radius, c.y + p.radius, c.z + p.radius}};
    case PrimitiveKind::Frustum: {
      if (p.round) {
        const double r = std::max(p.bottom_radius, p.top_radius);
        return {{c.x - r, c.y - r, c.z}, {c.x + r, c.y + r, c.z + p.height}};
      }
      const Aabb a = rotatedRectBounds(p, p.bottom_half, c.z, c.z + p.height);
      const Aabb b = rotatedRectBounds(p, p.top_half, c.z, c.z + p.height);
      return {{std::min(a.min.x, b.min.x), std::min(a.min.y, b.min.y), c.z},
              {std::max(a.max.x, b.max.x), std::max(a.max.y, b.max.y), c.z + p.height}};
    }
  }
  return {c, c};
}

Aabb boundsOf(const std::vector<Primitive>& primitives) {
  Aabb out{{kInf, kInf, kInf}, {-kInf, -kInf, -kInf}};
  for (const Primitive& p : primitives) {
    const Aabb b = boundsOf(p);
    out.min = {std::min(out.min.x, b.min.x), std::min(out.min.y, b.min.y),
               std::min(out.min.z, b.min.z)};
    out.max = {std::max(out.max.x, b.max.x), std::max(out.max.y, b.max.y),
               std::max(out.max.z, b.max.z)};
  }
  return out;
}

std::vector<Vec3> hullPoints(const Primitive& p, int segments) {
  std::vector<Vec3> out;
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  auto addRect = [&](Vec2 half, double z) {
    const Vec2 corners[4] = {
        {half.x, half.y}, {-half.x, half.y}, {-half.x, -half.y}, {half.x, -half.y}};
    for (const Vec2& q : corners) {
      out.push_back({p.center.x + c * q.x - s * q.y, p.center.y + s * q.x + c * q.y, z});
    }
  };
  auto addCircle = [&](double r, double z) {
    const int n = std::max(3, segments);
    for (int i = 0; i < n; ++i) {
      const double a = 2 * kPi * i / n;
      out.push_back({p.center.x + r * std::cos(a), p.center.y + r * std::sin(a), z});
    }
  };
  switch (p.kind) {
    case PrimitiveKind::Box:
      addRect({p.half.x, p.half.y}, p.center.z - p.half.z);
      addRect({p.half.x, p.half.y}, p.center.z + p.half.z);
      break;
    case PrimitiveKind::Cylinder:
      addCircle(p.radius, p.center.z - p.half_height);
      addCircle(p.radius, p.center.z + p.half_height);
      break;
    case PrimitiveKind::Sphere: break;
    case PrimitiveKind::Frustum:
      if (p.round) {
        addCircle(p.bottom_radius, p.center.z);
        if (p.top_radius > 0) {
          addCircle(p.top_radius, p.center.z + p.height);
        } else {
          out.push_back({p.center.x, p.center.y, p.center.z + p.height});
        }
      } else {
        addRect(p.bottom_half, p.center.z);
        addRect(p.top_half, p.center.z + p.height);
      }
      break;
  }
  return out;
}

const char* toString(PrimitiveKind kind) {
  switch (kind) {
    case PrimitiveKind::Box: return "box";
    case PrimitiveKind::Cylinder: return "cylinder";
    case PrimitiveKind::Sphere: return "sphere";
    case PrimitiveKind::Frustum: return "frustum";
  }
  return "?";
}

const char* toString(PrimitiveRole role) {
  switch (role) {
    case PrimitiveRole::Body: return "body";
    case PrimitiveRole::Roof: return "roof";
    case PrimitiveRole::Trunk: return "trunk";
    case PrimitiveRole::Crown: return "crown";
  }
  return "?";
}

}  // namespace fsd::worlds
