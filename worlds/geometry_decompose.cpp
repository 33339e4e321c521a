// Shape -> primitives (the table in the README, "Geometry"). Every shape fills its footprint
// (worlds/footprint.h) from z = 0 up to exactly `height`.
#include <algorithm>
#include <cmath>

#include "worlds/geometry.h"
#include "worlds/world.h"

namespace fsd::worlds {
namespace {

struct Maker {
  const Building& b;
  int index;
  double yaw;
  std::vector<Primitive>& out;

  // The footprint centre moved by `local`, an offset along the building's own axes.
  Vec3 at(Vec2 local, double z) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return {b.center.x + c * local.x - s * local.y, b.center.y + s * local.x + c * local.y, z};
  }

  Primitive base(PrimitiveKind kind, PrimitiveRole role) const {
    Primitive p;
    p.kind = kind;
    p.role = role;
    p.building = index;
    return p;
  }

  void box(Vec2 local, Vec2 half, double z0, double z1) {
    if (!(z1 - z0 > 0)) return;
    Primitive p = base(PrimitiveKind::Box, PrimitiveRole::Body);
    p.center = at(local, 0.5 * (z0 + z1));
    p.yaw = yaw;
    p.half = {half.x, half.y, 0.5 * (z1 - z0)};
    out.push_back(p);
  }

  void rectFrustum(Vec2 local, Vec2 bottom, Vec2 top, double z0, double z1) {
    if (!(z1 - z0 > 0)) return;
    Primitive p = base(PrimitiveKind::Frustum, PrimitiveRole::Roof);
    p.center = at(local, z0);
    p.yaw = yaw;
    p.height = z1 - z0;
    p.bottom_half = bottom;
    p.top_half = top;
    out.push_back(p);
  }

  void cylinder(double r, double z0, double z1, PrimitiveRole role = PrimitiveRole::Body) {
    if (!(z1 - z0 > 1e-6)) return;
    Primitive p = base(PrimitiveKind::Cylinder, role);
    p.center = at({0, 0}, 0.5 * (z0 + z1));
    p.radius = r;
    p.half_height = 0.5 * (z1 - z0);
    out.push_back(p);
  }

  void cone(double r, double z0, double z1) {
    if (!(z1 - z0 > 0)) return;
    Primitive p = base(PrimitiveKind::Frustum, PrimitiveRole::Roof);
    p.round = true;
    p.center = at({0, 0}, z0);
    p.height = z1 - z0;
    p.bottom_radius = r;
    p.top_radius = 0;
    out.push_back(p);
  }

  void sphere(double r, double z, PrimitiveRole role) {
    Primitive p = base(PrimitiveKind::Sphere, role);
    p.center = at({0, 0}, z);
    p.radius = r;
    out.push_back(p);
  }
};

// The roof height as the loader resolves it; a building made in code without one gets the
// default, so that a spire or a house roof never vanishes.
double roofHeightOf(const Building& b) {
  const double rh =
      b.roof_height > 0 && b.roof_height < b.height ? b.roof_height : defaultRoofHeight(b);
  return std::clamp(rh, 0.0, b.height);
}

bool hasSpire(const Building& b) {
  return b.roof == Roof::Spire && roofHeightOf(b) > 0;
}

}  // namespace

std::vector<Primitive> decompose(const Building& b, int index) {
  std::vector<Primitive> out;
  Maker m{b, index, degToRad(b.yaw_deg), out};
  const double H = b.height;
  const Vec2 half{b.size.x / 2, b.size.y / 2};
  const double r = half.x;
  const bool spire = hasSpire(b);
  const double bodyTop = spire ? H - roofHeightOf(b) : H;

  switch (b.shape) {
    case Shape::Box:
      m.box({0, 0}, half, 0, bodyTop);
      if (spire) m.rectFrustum({0, 0}, half, {0, 0}, bodyTop, H);
      break;

    case Shape::Cylinder:
      m.cylinder(r, 0, bodyTop);
      if (spire) m.cone(r, bodyTop, H);
      break;

    case Shape::Tiered: {
      const int n = std::max(1, b.tiers);
      const double th = bodyTop / n;
      Vec2 tierHalf = half;
      for (int k = 0; k < n; ++k) {
        if (k > 0) tierHalf = b.taper * tierHalf;
        m.box({0, 0}, tierHalf, k * th, k + 1 == n ? bodyTop : (k + 1) * th);
      }
      if (spire) m.rectFrustum({0, 0}, tierHalf, {0, 0}, bodyTop, H);
      break;
    }

    case Shape::Pagoda: {
      const int n = std::max(1, b.tiers);
      const double sh = H / n;
      Vec2 eaves = half;
      for (int k = 0; k < n; ++k) {
        if (k > 0) eaves = b.taper * eaves;
        const double z0 = k * sh, z1 = k + 1 == n ? H : (k + 1) * sh;
        const double roofBottom = z1 - kPagodaRoofFraction * (z1 - z0);
        m.box({0, 0}, kPagodaBodyScale * eaves, z0, roofBottom);
        // The roof rises from its eaves to the body of the storey above (the cap on the top
        // storey), so storeys meet without a gap.
        const Vec2 top =
            k + 1 == n ? kPagodaCapScale * eaves : (kPagodaBodyScale * b.taper) * eaves;
        m.rectFrustum({0, 0}, eaves, top, roofBottom, z1);
      }
      break;
    }

    case Shape::LShape: {
      // The same split as footprintOf: part A is the full-depth strip left of the cut, part B
      // the strip right of it below the cut.
      const double xCut = half.x - b.cut.x * b.size.x;
      const double yCut = half.y - b.cut.y * b.size.y;
      const Vec2 aHalf{(xCut + half.x) / 2, half.y}, aMid{(xCut - half.x) / 2, 0};
      const Vec2 bHalf{(half.x - xCut) / 2, (yCut + half.y) / 2},
          bMid{(half.x + xCut) / 2, (yCut - half.y) / 2};
      m.box(aMid, aHalf, 0, bodyTop);
      m.box(bMid, bHalf, 0, bodyTop);
      if (spire) {
        const bool aLarger = aHalf.x * aHalf.y >= bHalf.x * bHalf.y;
        m.rectFrustum(aLarger ? aMid : bMid, aLarger ? aHalf : bHalf, {0, 0}, bodyTop, H);
      }
      break;
    }

    case Shape::Dome:
      // Validation keeps height >= r; a dome exactly as high as its radius is a bare sphere.
      m.cylinder(r, 0, H - r);
      m.sphere(r, H - r, PrimitiveRole::Roof);
      break;

    case Shape::House: {
      const double roofBottom = H - roofHeightOf(b);
      m.box({0, 0}, half, 0, roofBottom);
      m.rectFrustum({0, 0}, half, {half.x, 0}, roofBottom, H);
      break;
    }

    case Shape::Tree: {
      const double trunk =
          std::min(b.size.x, std::max(kTreeTrunkMin, kTreeTrunkFraction * b.size.x)) / 2;
      const double crownZ = H - r;
      m.cylinder(trunk, 0, crownZ, PrimitiveRole::Trunk);
      m.sphere(r, crownZ, PrimitiveRole::Crown);
      break;
    }
  }
  return out;
}

std::vector<Primitive> decompose(const World& world) {
  std::vector<Primitive> out;
  for (std::size_t i = 0; i < world.buildings.size(); ++i) {
    const std::vector<Primitive> parts = decompose(world.buildings[i], static_cast<int>(i));
    out.insert(out.end(), parts.begin(), parts.end());
  }
  return out;
}

}  // namespace fsd::worlds
