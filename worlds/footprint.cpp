#include "worlds/footprint.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "worlds/world.h"

namespace fsd::worlds {
namespace {

// A rectangle [x0,x1] x [y0,y1] in the building's own frame, turned by yaw about the centre.
FootprintPart localRect(const Building& b, double x0, double x1, double y0, double y1) {
  const double c = std::cos(degToRad(b.yaw_deg)), s = std::sin(degToRad(b.yaw_deg));
  FootprintPart p;
  const Vec2 corners[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  p.polygon.reserve(4);
  for (const Vec2& q : corners) {
    p.polygon.push_back({b.center.x + c * q.x - s * q.y, b.center.y + s * q.x + c * q.y});
  }
  return p;
}

void project(const std::vector<Vec2>& poly, Vec2 axis, double& lo, double& hi) {
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  for (const Vec2& p : poly) {
    const double t = dot(p, axis);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
}

bool polygonsOverlap(const std::vector<Vec2>& a, const std::vector<Vec2>& b, double tol) {
  for (const auto* poly : {&a, &b}) {
    for (std::size_t i = 0; i < poly->size(); ++i) {
      const Vec2 e = (*poly)[(i + 1) % poly->size()] - (*poly)[i];
      const double len = norm(e);
      if (len == 0) continue;
      const Vec2 axis{-e.y / len, e.x / len};
      double alo, ahi, blo, bhi;
      project(a, axis, alo, ahi);
      project(b, axis, blo, bhi);
      if (std::min(ahi, bhi) - std::max(alo, blo) <= tol) return false;
    }
  }
  return true;
}

double distanceToSegment(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const double l2 = dot(ab, ab);
  const double t = l2 > 0 ? std::clamp(dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  return norm(p - (a + t * ab));
}

// Signed distance from p to a convex counter-clockwise polygon (negative inside).
double signedDistance(Vec2 p, const std::vector<Vec2>& poly) {
  bool inside = true;
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2 a = poly[i], b = poly[(i + 1) % poly.size()];
    if (cross(b - a, p - a) < 0) inside = false;
    d = std::min(d, distanceToSegment(p, a, b));
  }
  return inside ? -d : d;
}

bool partsOverlap(const FootprintPart& a, const FootprintPart& b, double tol) {
  if (a.circle && b.circle) return norm(a.center - b.center) < a.radius + b.radius - tol;
  if (a.circle) return signedDistance(a.center, b.polygon) < a.radius - tol;
  if (b.circle) return signedDistance(b.center, a.polygon) < b.radius - tol;
  return polygonsOverlap(a.polygon, b.polygon, tol);
}

}  // namespace

Footprint footprintOf(const Building& b) {
  Footprint f;
  const double hw = b.size.x / 2, hd = b.size.y / 2;
  switch (b.shape) {
    case Shape::Cylinder:
    case Shape::Dome:
    case Shape::Tree: {
      FootprintPart p;
      p.circle = true;
      p.center = b.center;
      p.radius = hw;
      f.parts.push_back(p);
      break;
    }
    case Shape::LShape: {
      const double xCut = hw - b.cut.x * b.size.x;
      const double yCut = hd - b.cut.y * b.size.y;
      f.parts.push_back(localRect(b, -hw, xCut, -hd, hd));
      f.parts.push_back(localRect(b, xCut, hw, -hd, yCut));
      break;
    }
    default: f.parts.push_back(localRect(b, -hw, hw, -hd, hd)); break;
  }
  return f;
}

Extent2 extentOf(const Footprint& f) {
  const double inf = std::numeric_limits<double>::infinity();
  Extent2 e{{inf, inf}, {-inf, -inf}};
  for (const FootprintPart& p : f.parts) {
    if (p.circle) {
      e.min.x = std::min(e.min.x, p.center.x - p.radius);
      e.min.y = std::min(e.min.y, p.center.y - p.radius);
      e.max.x = std::max(e.max.x, p.center.x + p.radius);
      e.max.y = std::max(e.max.y, p.center.y + p.radius);
    } else {
      for (const Vec2& q : p.polygon) {
        e.min.x = std::min(e.min.x, q.x);
        e.min.y = std::min(e.min.y, q.y);
        e.max.x = std::max(e.max.x, q.x);
        e.max.y = std::max(e.max.y, q.y);
      }
    }
  }
  return e;
}

bool footprintsOverlap(const Footprint& a, const Footprint& b, double tolerance) {
  for (const FootprintPart& pa : a.parts) {
    for (const FootprintPart& pb : b.parts) {
      if (partsOverlap(pa, pb, tolerance)) return true;
    }
  }
  return false;
}

}  // namespace fsd::worlds
