#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>

#include "support/support.h"
#include "worlds/footprint.h"
#include "worlds/geometry.h"
#include "worlds/world.h"
#include "worlds/world_json.h"

using namespace fsd::worlds;

namespace {

Primitive box(Vec3 c, Vec3 half, double yaw = 0) {
  Primitive p;
  p.kind = PrimitiveKind::Box;
  p.center = c;
  p.half = half;
  p.yaw = yaw;
  return p;
}

Primitive cylinder(Vec3 c, double r, double hh) {
  Primitive p;
  p.kind = PrimitiveKind::Cylinder;
  p.center = c;
  p.radius = r;
  p.half_height = hh;
  return p;
}

Primitive sphere(Vec3 c, double r) {
  Primitive p;
  p.kind = PrimitiveKind::Sphere;
  p.center = c;
  p.radius = r;
  return p;
}

Primitive rectFrustum(Vec3 c, Vec2 bottom, Vec2 top, double h, double yaw = 0) {
  Primitive p;
  p.kind = PrimitiveKind::Frustum;
  p.center = c;
  p.bottom_half = bottom;
  p.top_half = top;
  p.height = h;
  p.yaw = yaw;
  return p;
}

Primitive roundFrustum(Vec3 c, double r0, double r1, double h) {
  Primitive p;
  p.kind = PrimitiveKind::Frustum;
  p.round = true;
  p.center = c;
  p.bottom_radius = r0;
  p.top_radius = r1;
  p.height = h;
  return p;
}

// Uniform doubles from the raw 64-bit output: byte-stable across standard libraries.
struct Rng {
  std::mt19937_64 g;
  explicit Rng(std::uint64_t seed) : g(seed) {}
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(g() >> 11) * 0x1.0p-53);
  }
  Vec3 inBox(const Aabb& b, double grow) {
    return {uniform(b.min.x - grow, b.max.x + grow), uniform(b.min.y - grow, b.max.y + grow),
            uniform(b.min.z - grow, b.max.z + grow)};
  }
  Vec3 unit() {
    for (;;) {
      const Vec3 v{uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)};
      const double n = norm(v);
      if (n > 0.1 && n <= 1) return (1.0 / n) * v;
    }
  }
};

std::optional<double> ray(const Primitive& p, Vec3 o, Vec3 d, double t_max = 1e9) {
  return intersectRay(p, o, d, t_max);
}

// A random primitive of each kind in turn, frustums with ridges, apexes and wider tops too.
Primitive randomPrimitive(Rng& rng, int i) {
  const Vec3 c{rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(0, 10)};
  const double yaw = rng.uniform(-3.2, 3.2);
  const Vec2 bottom{rng.uniform(0.5, 8), rng.uniform(0.5, 8)};
  switch (i % 8) {
    case 0: return box(c, {bottom.x, bottom.y, rng.uniform(0.5, 20)}, yaw);
    case 1: return cylinder(c, bottom.x, rng.uniform(0.5, 20));
    case 2: return sphere(c, bottom.x);
    case 3: return rectFrustum(c, bottom, {0, 0}, rng.uniform(0.5, 20), yaw);
    case 4: return rectFrustum(c, bottom, {bottom.x, 0}, rng.uniform(0.5, 20), yaw);
    case 5:
      return rectFrustum(c, bottom, {rng.uniform(0, 10), rng.uniform(0, 10)}, rng.uniform(0.5, 20),
                         yaw);
    case 6: return roundFrustum(c, bottom.x, 0, rng.uniform(0.5, 20));
    default: return roundFrustum(c, bottom.x, rng.uniform(0, 10), rng.uniform(0.5, 20));
  }
}

}  // namespace

TEST_CASE("box distances, inside test and rays match the analytic values", "[geometry]") {
  const Primitive b = box({0, 0, 5}, {2, 1, 5});
  CHECK(signedDistance(b, {0, 0, 5}) == Approx(-1));
  CHECK(signedDistance(b, {5, 0, 5}) == Approx(3));
  CHECK(signedDistance(b, {3, 2, 5}) == Approx(std::sqrt(2.0)));   // beside a vertical edge
  CHECK(signedDistance(b, {3, 2, 11}) == Approx(std::sqrt(3.0)));  // beyond a corner
  CHECK(distance(b, {1, 0, 5}) == 0);
  CHECK(contains(b, {1.9, 0.9, 9.9}));
  CHECK_FALSE(contains(b, {2.1, 0, 5}));

  // Turned by 90 degrees, its own x runs along world y.
  const Primitive turned = box({0, 0, 5}, {2, 1, 5}, kPi / 2);
  CHECK(signedDistance(turned, {0, 3, 5}) == Approx(1));
  CHECK(signedDistance(turned, {3, 0, 5}) == Approx(2));

  CHECK(*ray(b, {-10, 0, 5}, {1, 0, 0}) == Approx(8));
  CHECK(*ray(b, {-10, 0, 5}, {2, 0, 0}) == Approx(4));  // t in units of |dir|
  CHECK(*ray(b, {0, 0, 20}, {0, 0, -1}) == Approx(10));
  CHECK(*ray(b, {0.5, 0.5, 5}, {1, 0, 0}) == 0);         // starts inside
  CHECK_FALSE(ray(b, {-10, 5, 5}, {1, 0, 0}));           // passes beside
  CHECK_FALSE(ray(b, {-10, 0, 5}, {-1, 0, 0}));          // points away
  CHECK_FALSE(ray(b, {-10, 0, 5}, {1, 0, 0}, 7.9));      // ends before it
  CHECK(*ray(b, {-10, 0, 10}, {1, 0, 0}) == Approx(8));  // grazes the top face
  CHECK_FALSE(ray(b, {-10, 0, 10.001}, {1, 0, 0}));
}

TEST_CASE("cylinder and sphere distances and rays match the analytic values", "[geometry]") {
  const Primitive c = cylinder({0, 0, 5}, 2, 5);
  CHECK(signedDistance(c, {0, 0, 5}) == Approx(-2));
  CHECK(signedDistance(c, {0, 0, 9.5}) == Approx(-0.5));
  CHECK(signedDistance(c, {0, 5, 5}) == Approx(3));
  CHECK(signedDistance(c, {3, 0, 11}) == Approx(std::sqrt(2.0)));  // beyond the top rim
  CHECK(signedDistance(c, {0, 0, -1}) == Approx(1));
  CHECK(contains(c, {1.4, 1.4, 0.1}));
  CHECK_FALSE(contains(c, {1.5, 1.5, 5}));
  CHECK(*ray(c, {-10, 0, 5}, {1, 0, 0}) == Approx(8));
  CHECK(*ray(c, {0, 0, 20}, {0, 0, -1}) == Approx(10));
  CHECK(*ray(c, {-10, 2, 5}, {1, 0, 0}) == Approx(10));  // tangent to the side
  CHECK_FALSE(ray(c, {-10, 2.001, 5}, {1, 0, 0}));
  CHECK(*ray(c, {-5, 0, 14}, {1, 0, -1}) == Approx(4));  // enters through the top at (-1, 0, 10)
  CHECK(*ray(c, {0, 0, 0}, {1, 1, 1}) == 0);

  const Primitive s = sphere({1, 2, 3}, 2);
  CHECK(signedDistance(s, {1, 2, 3}) == Approx(-2));
  CHECK(signedDistance(s, {1, 2, 8}) == Approx(3));
  CHECK(*ray(s, {1, 2, -10}, {0, 0, 1}) == Approx(11));
  CHECK(*ray(s, {1, 2, -10}, {0, 0, 0.5}) == Approx(22));
  CHECK(*ray(s, {-9, 4, 3}, {1, 0, 0}) == Approx(10));  // tangent
  CHECK_FALSE(ray(s, {-9, 4.001, 3}, {1, 0, 0}));
  CHECK_FALSE(ray(s, {1, 2, 10}, {0, 0, 1}));
  CHECK(*ray(s, {1, 2, 4}, {0, 0, 1}) == 0);
}

TEST_CASE("a pyramid's distances are exact on faces, edges and its apex", "[geometry]") {
  const Primitive p = rectFrustum({0, 0, 0}, {2, 2}, {0, 0}, 4);       // sides x = 2 - z / 2
  CHECK(signedDistance(p, {0, 0, 1}) == Approx(-1));                   // nearest the bottom
  CHECK(signedDistance(p, {0, 0, 2}) == Approx(-2 / std::sqrt(5.0)));  // nearest a side
  CHECK(signedDistance(p, {0, 0, 6}) == Approx(2));                    // above the apex
  CHECK(signedDistance(p, {3, 0, 1}) == Approx(3 / std::sqrt(5.0)));   // off a side face
  CHECK(signedDistance(p, {0, -3, 1}) == Approx(3 / std::sqrt(5.0)));
  CHECK(signedDistance(p, {3, 0, 0}) == Approx(1));                // off a bottom edge
  CHECK(signedDistance(p, {3, 3, -1}) == Approx(std::sqrt(3.0)));  // off a bottom corner
  CHECK(contains(p, {0.9, 0.9, 2}));
  CHECK_FALSE(contains(p, {1.1, 0, 2}));

  CHECK(*ray(p, {-10, 0, 1}, {1, 0, 0}) == Approx(8.5));
  CHECK(*ray(p, {0, 0, 10}, {0, 0, -1}) == Approx(6));
  CHECK(*ray(p, {-10, 0, 4}, {1, 0, 0}) == Approx(10));  // through the apex only
  CHECK_FALSE(ray(p, {-10, 0, 4.001}, {1, 0, 0}));
  CHECK_FALSE(ray(p, {-10, 0, -0.001}, {1, 0, 0}));

  // Turning it by 45 degrees puts a side face's normal along the world diagonal.
  const Primitive t = rectFrustum({0, 0, 0}, {2, 2}, {0, 0}, 4, kPi / 4);
  CHECK(signedDistance(t, {3 / std::sqrt(2.0), 3 / std::sqrt(2.0), 1}) ==
        Approx(3 / std::sqrt(5.0)));
}

TEST_CASE("a ridge roof's distances are exact along the ridge and the gable", "[geometry]") {
  const Primitive r = rectFrustum({0, 0, 0}, {3, 2}, {3, 0}, 2);  // ridge along x at z = 2
  CHECK(signedDistance(r, {0, 0, 3}) == Approx(1));
  CHECK(signedDistance(r, {-2, 0, 3}) == Approx(1));
  CHECK(signedDistance(r, {5, 0, 2.5}) == Approx(std::sqrt(4.25)));  // beyond the ridge's end
  CHECK(signedDistance(r, {5, 0, 1}) == Approx(2));                  // off the gable
  CHECK(signedDistance(r, {0, 2, 1}) == Approx(std::sqrt(0.5)));     // off a slope
  CHECK(signedDistance(r, {0, 3, 0}) == Approx(1));                  // off the eave
  CHECK(signedDistance(r, {0, 0, 0.5}) == Approx(-0.5));
  CHECK(*ray(r, {0, 0, 10}, {0, 0, -1}) == Approx(8));
  CHECK(*ray(r, {0, -10, 1}, {0, 1, 0}) == Approx(9));
  CHECK(*ray(r, {-10, 0, 2}, {1, 0, 0}) == Approx(7));  // along the ridge line
  CHECK_FALSE(ray(r, {0, -10, 2.001}, {0, 1, 0}));

  // A frustum with equal faces is a box: the two must agree everywhere.
  const Primitive asFrustum = rectFrustum({1, 2, 0}, {3, 2}, {3, 2}, 5, 0.3);
  const Primitive asBox = box({1, 2, 2.5}, {3, 2, 2.5}, 0.3);
  Rng rng(7);
  for (int i = 0; i < 500; ++i) {
    const Vec3 q = rng.inBox(boundsOf(asBox), 3);
    CHECK(signedDistance(asFrustum, q) == Approx(signedDistance(asBox, q)).margin(1e-9));
  }
}

TEST_CASE("cones and round frustums are exact in the (rho, z) plane", "[geometry]") {
  const Primitive c = roundFrustum({0, 0, 0}, 2, 0, 4);  // side 2 rho + z = 4
  CHECK(signedDistance(c, {0, 0, 6}) == Approx(2));
  CHECK(signedDistance(c, {0, 0, 1}) == Approx(-1));
  CHECK(signedDistance(c, {3, 0, 1}) == Approx(3 / std::sqrt(5.0)));
  CHECK(signedDistance(c, {0, 3, 1}) == Approx(3 / std::sqrt(5.0)));
  CHECK(signedDistance(c, {0, 0, 2}) == Approx(-2 / std::sqrt(5.0)));
  CHECK(signedDistance(c, {3, 0, -1}) == Approx(std::sqrt(2.0)));  // off the bottom rim
  CHECK(*ray(c, {-10, 0, 1}, {1, 0, 0}) == Approx(8.5));
  CHECK(*ray(c, {0, 0, 10}, {0, 0, -1}) == Approx(6));
  CHECK(*ray(c, {-10, 0, 4}, {1, 0, 0}) == Approx(10));  // through the apex
  CHECK_FALSE(ray(c, {-10, 0.001, 4}, {1, 0, 0}));
  CHECK(*ray(c, {0, 0, 3}, {1, 0, 0}) == 0);

  const Primitive f = roundFrustum({0, 0, 1}, 2, 1, 4);
  CHECK(signedDistance(f, {0, 0, 6}) == Approx(1));
  CHECK(signedDistance(f, {0.5, 0, 5.5}) == Approx(0.5));
  CHECK(signedDistance(f, {3, 0, 6}) == Approx(std::sqrt(5.0)));       // off the top rim
  CHECK(signedDistance(f, {3, 0, 5}) == Approx(8 / std::sqrt(17.0)));  // off the side
  CHECK(*ray(f, {0.5, 0, 10}, {0, 0, -1}) == Approx(5));
}

TEST_CASE("random points and rays agree with the signed distance", "[geometry]") {
  Rng rng(42);
  for (int i = 0; i < 400; ++i) {
    const Primitive p = randomPrimitive(rng, i);
    const Aabb b = boundsOf(p);
    INFO("primitive " << i << " kind " << toString(p.kind));
    for (int j = 0; j < 40; ++j) {
      const Vec3 q = rng.inBox(b, 4);
      const double sd = signedDistance(p, q);
      if (std::abs(sd) > 1e-9) REQUIRE(contains(p, q) == (sd < 0));
      // Inside the bounds, or far enough out.
      if (q.x < b.min.x || q.y < b.min.y || q.z < b.min.z || q.x > b.max.x || q.y > b.max.y ||
          q.z > b.max.z) {
        REQUIRE(sd > 0);
      }
      // Exact: a surface point lies at |sd| (foot along the gradient), and no surface is nearer
      // (no ray from q hits sooner; a ball of radius |sd| round an inside point stays inside).
      const double e = 1e-6;
      const Vec3 g{(signedDistance(p, q + Vec3{e, 0, 0}) - signedDistance(p, q - Vec3{e, 0, 0})),
                   (signedDistance(p, q + Vec3{0, e, 0}) - signedDistance(p, q - Vec3{0, e, 0})),
                   (signedDistance(p, q + Vec3{0, 0, e}) - signedDistance(p, q - Vec3{0, 0, e}))};
      if (std::abs(norm(g) / (2 * e) - 1) < 1e-3) {
        REQUIRE(std::abs(signedDistance(p, q - sd * normalized(g))) < 1e-4);
      }
      for (int k = 0; k < 5; ++k) {
        const Vec3 u = rng.unit();
        if (sd > 0) {
          const auto t = ray(p, q, u);
          if (t) REQUIRE(*t >= sd - 1e-9);
        } else {
          REQUIRE(contains(p, q + (0.999 * -sd) * u));
        }
      }
    }
    for (int j = 0; j < 40; ++j) {
      const Vec3 o = rng.inBox(b, 10);
      const Vec3 target = rng.inBox(b, 1);
      const Vec3 d = rng.uniform(0.1, 3) * (target - o);
      const double t_max = 1.5;
      const auto t = intersectRay(p, o, d, t_max);
      if (t) {
        REQUIRE(*t >= 0);
        REQUIRE(*t <= t_max);
        const Vec3 hit = o + *t * d;
        if (*t > 0) {
          REQUIRE(std::abs(signedDistance(p, hit)) < 1e-6);
          const double before = *t - 1e-5 / norm(d);
          if (before > 0) REQUIRE_FALSE(contains(p, o + before * d));
          for (int k = 0; k < 50; ++k) REQUIRE_FALSE(contains(p, o + (*t * k / 50.0) * d));
        } else {
          REQUIRE(signedDistance(p, o) <= 1e-9);
        }
      } else {
        for (int k = 0; k <= 200; ++k) REQUIRE_FALSE(contains(p, o + (t_max * k / 200.0) * d));
      }
    }
  }
}

TEST_CASE("hull points are the corners and rings of a primitive", "[geometry]") {
  const auto corners = hullPoints(box({0, 0, 5}, {2, 1, 5}));
  REQUIRE(corners.size() == 8);
  CHECK(corners[0].x == Approx(2));
  CHECK(corners[0].y == Approx(1));
  CHECK(corners[0].z == Approx(0));
  CHECK(corners[7].z == Approx(10));
  CHECK(hullPoints(cylinder({0, 0, 5}, 2, 5), 16).size() == 32);
  CHECK(hullPoints(roundFrustum({0, 0, 0}, 2, 0, 4), 16).size() == 17);
  CHECK(hullPoints(sphere({0, 0, 0}, 1)).empty());
  for (const Vec3& v : hullPoints(rectFrustum({1, 1, 0}, {3, 2}, {3, 0}, 2, 0.7))) {
    CHECK(signedDistance(rectFrustum({1, 1, 0}, {3, 2}, {3, 0}, 2, 0.7), v) ==
          Approx(0).margin(1e-9));
  }
}

namespace {

Building building(Shape shape, Vec2 size, double height) {
  Building b;
  b.id = "b";
  b.shape = shape;
  b.center = {10, -5};
  b.size = size;
  b.height = height;
  b.roof = defaultRoof(shape);
  b.roof_height = defaultRoofHeight(b);
  return b;
}

bool anyContains(const std::vector<Primitive>& ps, Vec3 q) {
  for (const Primitive& p : ps) {
    if (contains(p, q)) return true;
  }
  return false;
}

double top(const std::vector<Primitive>& ps) {
  return boundsOf(ps).max.z;
}

}  // namespace

TEST_CASE("each shape decomposes into the documented primitives", "[geometry]") {
  SECTION("box, with and without a spire") {
    Building b = building(Shape::Box, {20, 10}, 40);
    auto ps = decompose(b, 3);
    REQUIRE(ps.size() == 1);
    CHECK(ps[0].building == 3);
    CHECK(ps[0].kind == PrimitiveKind::Box);
    b.roof = Roof::Spire;
    b.roof_height = 12;
    ps = decompose(b, 0);
    REQUIRE(ps.size() == 2);
    CHECK(ps[1].role == PrimitiveRole::Roof);
    CHECK(boundsOf(ps[0]).max.z == Approx(28));
    CHECK(top(ps) == Approx(40));
    CHECK(anyContains(ps, {10, -5, 39.9}));
    CHECK_FALSE(anyContains(ps, {14, -5, 39}));  // the spire narrows to its point
  }
  SECTION("cylinder with a spire ends in a cone at the height") {
    Building b = building(Shape::Cylinder, {8, 8}, 30);
    b.roof = Roof::Spire;
    b.roof_height = 10;
    const auto ps = decompose(b, 0);
    REQUIRE(ps.size() == 2);
    CHECK(ps[1].round);
    CHECK(ps[1].top_radius == 0);
    CHECK(top(ps) == Approx(30));
  }
  SECTION("tiered: equal tier heights, each tier taper x the one below") {
    Building b = building(Shape::Tiered, {20, 20}, 60);
    b.tiers = 3;
    b.taper = 0.5;
    const auto ps = decompose(b, 0);
    REQUIRE(ps.size() == 3);
    CHECK(ps[2].half.x == Approx(2.5));
    CHECK(ps[2].half.z == Approx(10));
    CHECK(anyContains(ps, {10 + 9, -5, 19}));
    CHECK_FALSE(anyContains(ps, {10 + 9, -5, 21}));
    CHECK(anyContains(ps, {10 + 4.9, -5, 39}));
    CHECK_FALSE(anyContains(ps, {10 + 4.9, -5, 41}));
    CHECK(top(ps) == Approx(60));
  }
  SECTION("pagoda: each storey's eaves overhang its body and the storey above") {
    Building b = building(Shape::Pagoda, {20, 20}, 30);
    b.tiers = 3;
    b.taper = 0.8;
    const auto ps = decompose(b, 0);
    REQUIRE(ps.size() == 6);
    for (int k = 0; k < 3; ++k) {
      CHECK(ps[2 * k].kind == PrimitiveKind::Box);
      CHECK(ps[2 * k + 1].role == PrimitiveRole::Roof);
      CHECK(ps[2 * k + 1].bottom_half.x > ps[2 * k].half.x);  // flared past its own body
      if (k < 2) CHECK(ps[2 * k + 1].bottom_half.x > ps[2 * k + 2].half.x);
    }
    CHECK(ps[1].bottom_half.x == Approx(10));
    CHECK(top(ps) == Approx(30));
  }
  SECTION("lshape: the +x+y corner is cut away, a spire sits on the larger part") {
    Building b = building(Shape::LShape, {20, 20}, 10);
    auto ps = decompose(b, 0);
    REQUIRE(ps.size() == 2);
    CHECK(anyContains(ps, {10 - 5, -5 + 5, 5}));
    CHECK(anyContains(ps, {10 + 5, -5 - 5, 5}));
    CHECK_FALSE(anyContains(ps, {10 + 5, -5 + 5, 5}));
    b.roof = Roof::Spire;
    b.roof_height = 4;
    b.cut = {0.25, 0.5};  // part A: x in [-10, 5], the larger
    ps = decompose(b, 0);
    REQUIRE(ps.size() == 3);
    CHECK(ps[2].center.x == Approx(10 - 2.5));
    CHECK(top(ps) == Approx(10));
  }
  SECTION("dome: cylinder plus a sphere of the same radius; a bare sphere when as high") {
    Building b = building(Shape::Dome, {20, 20}, 25);
    auto ps = decompose(b, 0);
    REQUIRE(ps.size() == 2);
    CHECK(ps[0].half_height == Approx(7.5));
    CHECK(ps[1].kind == PrimitiveKind::Sphere);
    CHECK(ps[1].center.z == Approx(15));
    CHECK(top(ps) == Approx(25));
    b.height = 10;
    ps = decompose(b, 0);
    REQUIRE(ps.size() == 1);
    CHECK(ps[0].kind == PrimitiveKind::Sphere);
  }
  SECTION("house: a box and a ridge along its own x axis") {
    Building b = building(Shape::House, {12, 8}, 10);
    b.roof_height = 4;
    b.yaw_deg = 90;  // own x now runs north
    const auto ps = decompose(b, 0);
    REQUIRE(ps.size() == 2);
    CHECK(ps[1].top_half.x == Approx(6));
    CHECK(ps[1].top_half.y == 0);
    CHECK(anyContains(ps, {10, -5 + 5.9, 9.9}));    // along the ridge
    CHECK_FALSE(anyContains(ps, {10 + 3, -5, 9}));  // down a slope
    CHECK(top(ps) == Approx(10));
  }
  SECTION("tree: a trunk up to the crown's centre and a crown touching the height") {
    const Building b = building(Shape::Tree, {6, 6}, 10);
    const auto ps = decompose(b, 0);
    REQUIRE(ps.size() == 2);
    CHECK(ps[0].role == PrimitiveRole::Trunk);
    CHECK(ps[0].radius == Approx(0.36));
    CHECK(boundsOf(ps[0]).max.z == Approx(7));
    CHECK(ps[1].role == PrimitiveRole::Crown);
    CHECK(ps[1].radius == Approx(3));
    CHECK(top(ps) == Approx(10));
  }
}

TEST_CASE("every primitive of the demo world stays in its footprint and height", "[geometry]") {
  const World w = loadWorld(fsd::test::exampleWorld("demo"));
  const auto all = decompose(w);
  REQUIRE(all.size() >= w.buildings.size());
  std::vector<std::vector<Primitive>> per(w.buildings.size());
  for (const Primitive& p : all) {
    REQUIRE(p.building >= 0);
    REQUIRE(p.building < static_cast<int>(w.buildings.size()));
    per[p.building].push_back(p);
  }
  const double tol = 1e-9;
  for (std::size_t i = 0; i < w.buildings.size(); ++i) {
    const Building& b = w.buildings[i];
    INFO("building " << b.id);
    REQUIRE_FALSE(per[i].empty());
    const Extent2 e = extentOf(footprintOf(b));
    for (const Primitive& p : per[i]) {
      const Aabb a = boundsOf(p);
      CHECK(a.min.x >= e.min.x - tol);
      CHECK(a.min.y >= e.min.y - tol);
      CHECK(a.max.x <= e.max.x + tol);
      CHECK(a.max.y <= e.max.y + tol);
      CHECK(a.max.z <= b.height + tol);
      // Only a dome lower than its diameter reaches below the ground (where it is hidden).
      if (!(b.shape == Shape::Dome && b.height < b.size.x)) CHECK(a.min.z >= -tol);
    }
    CHECK(top(per[i]) == Approx(b.height));
    // Points of the footprint just above the ground are inside, except under pagoda eaves.
    if (b.shape != Shape::Pagoda) {
      CHECK(anyContains(per[i], {b.center.x, b.center.y, 0.05}));
    }
  }
}
