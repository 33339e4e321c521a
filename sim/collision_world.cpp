#include "sim/collision_world.h"

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "worlds/world.h"

namespace fsd::sim {

using worlds::Primitive;
using worlds::Vec3;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
// The broad phase's boxes are the primitives' exact bounds grown by this much, so that Bullet's
// float boxes (2.4e-4 m rounding at 3 km from the origin) never lose a primitive.
constexpr double kBroadPad = 0.02;
// The narrow phase's resolution, in metres along the move: a free move keeps at least the
// radius minus half of it, a blocked move stops within it of the exact first contact.
constexpr double kSweepTol = kSweepToleranceM;
constexpr double kGolden = 0.6180339887498949;

btVector3 bt(Vec3 v) {
  return btVector3(btScalar(v.x), btScalar(v.y), btScalar(v.z));
}

void* tag(std::size_t i) {
  return reinterpret_cast<void*>(static_cast<std::uintptr_t>(i + 1));
}
int untag(const btBroadphaseProxy* proxy) {
  return static_cast<int>(reinterpret_cast<std::uintptr_t>(proxy->m_clientObject)) - 1;
}

// Collects the primitives whose boxes a broad-phase query meets.
struct Collect : btBroadphaseRayCallback {
  std::vector<int>* out = nullptr;
  bool process(const btBroadphaseProxy* proxy) override {
    out->push_back(untag(proxy));
    return true;
  }
};

// The first t in [0, t_max] at which the sphere of radius r centred on a + t d touches the
// primitive, or nullopt when it stays clear. f(t) = distance(p, a + t d) is convex along the
// segment (the primitive is convex) and L-Lipschitz (L = |d|), so: a golden-section search for
// its minimum that stops at the first point within r (or when the Lipschitz bound shows that
// none can be), then a bisection for where f falls to r, f decreasing before that point.
std::optional<double> firstContact(const Primitive& p, Vec3 a, Vec3 d, double L, double r,
                                   double t_max) {
  auto f = [&](double t) { return worlds::distance(p, a + t * d); };
  // The least f can be over [ta, tb], from its values at the ends.
  auto bound = [L](double ta, double fa, double tb, double fb) {
    return 0.5 * (fa + fb - (tb - ta) * L);
  };
  double lo = 0, f_lo = f(0);
  if (f_lo <= r) return 0.0;
  if (f_lo - r > t_max * L) return std::nullopt;  // out of reach of this part of the move
  double hi = t_max, f_hi = f(hi);
  if (f_hi > r) {
    if (bound(lo, f_lo, hi, f_hi) > r) return std::nullopt;
    double x1 = hi - kGolden * (hi - lo), x2 = lo + kGolden * (hi - lo);
    double f1 = f(x1), f2 = f(x2);
    for (;;) {
      if (f1 <= r) {  // the contact lies in [lo, x1]
        hi = x1;
        break;
      }
      if (f2 <= r) {  // in [x1, x2]
        lo = x1;
        hi = x2;
        break;
      }
      const double least =
          std::min({bound(lo, f_lo, x1, f1), bound(x1, f1, x2, f2), bound(x2, f2, hi, f_hi)});
      if (least > r || (hi - lo) * L <= kSweepTol) return std::nullopt;
      if (f1 <= f2) {
        hi = x2, f_hi = f2, x2 = x1, f2 = f1;
        x1 = hi - kGolden * (hi - lo), f1 = f(x1);
      } else {
        lo = x1, f_lo = f1, x1 = x2, f1 = f2;
        x2 = lo + kGolden * (hi - lo), f2 = f(x2);
      }
    }
  }
  // f(lo) > r >= f(hi): the sublevel set {f <= r} is an interval, so f crosses r once here.
  while ((hi - lo) * L > kSweepTol) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) <= r ? hi : lo) = mid;
  }
  return lo;
}

// The outward unit normal of the primitive at (or the direction from it to) q: the gradient of
// the signed distance, by central differences (outside a convex set it is smooth).
Vec3 outward(const Primitive& p, Vec3 q, Vec3 fallback) {
  constexpr double h = 1e-6;
  const Vec3 g{worlds::signedDistance(p, {q.x + h, q.y, q.z}) -
                   worlds::signedDistance(p, {q.x - h, q.y, q.z}),
               worlds::signedDistance(p, {q.x, q.y + h, q.z}) -
                   worlds::signedDistance(p, {q.x, q.y - h, q.z}),
               worlds::signedDistance(p, {q.x, q.y, q.z + h}) -
                   worlds::signedDistance(p, {q.x, q.y, q.z - h})};
  const double n = norm(g);
  return n > 1e-9 ? (1 / n) * g : fallback;
}

// The contact of a sphere centred at c with the primitive: the primitive's nearest point and
// the normal from it towards c.
Contact contactWith(const Primitive& p, Vec3 c, Vec3 fallback, std::string building) {
  const Vec3 n = outward(p, c, fallback);
  const double sd = worlds::signedDistance(p, c);
  return Contact{c - sd * n, n, std::move(building)};
}
}  // namespace

struct CollisionWorld::Impl {
  std::vector<Primitive> primitives;
  std::vector<std::string> building_ids;
  btDbvtBroadphase broadphase;
  std::vector<btBroadphaseProxy*> proxies;
  std::vector<int> candidates;  // scratch of one query

  ~Impl() {
    for (btBroadphaseProxy* p : proxies) broadphase.destroyProxy(p, nullptr);
  }

  void build() {
    for (std::size_t i = 0; i < primitives.size(); ++i) {
      const worlds::Aabb b = worlds::boundsOf(primitives[i]);
      const Vec3 pad{kBroadPad, kBroadPad, kBroadPad};
      // Group 1, mask 0: no overlapping pairs are ever made, the tree only answers queries.
      proxies.push_back(broadphase.createProxy(bt(b.min - pad), bt(b.max + pad),
                                               BOX_SHAPE_PROXYTYPE, tag(i), 1, 0, nullptr));
    }
    broadphase.m_sets[0].optimizeTopDown();
  }

  // The primitives whose (padded) boxes come within `r` of the box of a-b, and for longer
  // moves of the segment itself (Bullet's ray test against the boxes grown by r).
  const std::vector<int>& near(Vec3 a, Vec3 b, double r) {
    candidates.clear();
    Collect cb;
    cb.out = &candidates;
    const btScalar e = static_cast<btScalar>(r);
    const btVector3 ext(e, e, e);
    const Vec3 d = b - a;
    if (norm(d) < 1e-3) {
      const Vec3 lo{std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)};
      const Vec3 hi{std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)};
      broadphase.aabbTest(bt(lo) - ext, bt(hi) + ext, cb);
      return candidates;
    }
    // What Bullet's own convex sweep sets up for its broad phase.
    const btVector3 from = bt(a), dir = bt(b) - from;
    const btVector3 unit = dir.normalized();
    for (int k = 0; k < 3; ++k) {
      cb.m_rayDirectionInverse[k] = unit[k] == 0 ? btScalar(BT_LARGE_FLOAT) : 1 / unit[k];
      cb.m_signs[k] = cb.m_rayDirectionInverse[k] < 0;
    }
    cb.m_lambda_max = unit.dot(dir);
    broadphase.rayTest(from, from + dir, cb, -ext, ext);
    return candidates;
  }

  std::string idOf(int building) const {
    if (building < 0 || building >= static_cast<int>(building_ids.size())) return worlds::kGroundId;
    return building_ids[static_cast<std::size_t>(building)];
  }
};

std::optional<RangeProblem> findProblem(const CollisionConfig& c) {
  if (auto p = rangeProblem("uav_radius", c.uav_radius, 0.01, 10, "metres")) return p;
  if (auto p = rangeProblem("contact_margin", c.contact_margin, 0, 1, "metres")) return p;
  return rangeProblem("hull_margin", c.hull_margin, 0, 0.1, "metres");
}

CollisionWorld::CollisionWorld(const worlds::World& world, Config config)
    : CollisionWorld(world, worlds::decompose(world), config) {}

CollisionWorld::CollisionWorld(const worlds::World& world, const std::vector<Primitive>& primitives,
                               Config config)
    : config_(config) {
  if (const auto p = findProblem(config_)) throwRangeProblem("collision", *p);
  impl_ = std::make_unique<Impl>();
  for (const auto& b : world.buildings) impl_->building_ids.push_back(b.id);
  impl_->primitives = primitives;
  impl_->build();
}

CollisionWorld::~CollisionWorld() = default;

std::optional<Contact> CollisionWorld::overlap(Vec3 p) const {
  const double r = config_.uav_radius;
  std::optional<Contact> best;
  double best_depth = 0;
  // The ground is the exact plane z = 0.
  if (p.z - r < 0) {
    best = Contact{{p.x, p.y, 0}, {0, 0, 1}, worlds::kGroundId};
    best_depth = p.z - r;
  }
  // The deepest primitive within the radius, by the exact signed distance.
  int best_i = -1;
  for (int i : impl_->near(p, p, r)) {
    const double depth =
        worlds::signedDistance(impl_->primitives[static_cast<std::size_t>(i)], p) - r;
    if (depth < best_depth) best_depth = depth, best_i = i;
  }
  if (best_i >= 0) {
    const Primitive& prim = impl_->primitives[static_cast<std::size_t>(best_i)];
    best = contactWith(prim, p, {0, 0, 1}, impl_->idOf(prim.building));
  }
  return best;
}

MoveCheck CollisionWorld::checkMove(Vec3 from, Vec3 to) const {
  MoveCheck out;
  out.reached = to;
  if (auto c = overlap(from)) {
    out.free = false;
    out.fraction = 0;
    out.reached = from;
    out.contact = std::move(c);
    return out;
  }
  const Vec3 delta = to - from;
  const double length = norm(delta);
  if (length <= 0) return out;

  const double r = config_.uav_radius;
  double hit = kInf;
  std::optional<Contact> contact;
  if (to.z < r) {
    const double t = (from.z - r) / (from.z - to.z);
    hit = t;
    const Vec3 c = from + t * delta;
    contact = Contact{{c.x, c.y, 0}, {0, 0, 1}, worlds::kGroundId};
  }
  // Bullet's broad phase names the primitives near the segment; the exact geometry decides.
  double first = std::min(1.0, hit);
  int first_i = -1;
  for (int i : impl_->near(from, to, r)) {
    const auto t =
        firstContact(impl_->primitives[static_cast<std::size_t>(i)], from, delta, length, r, first);
    if (t && (first_i < 0 ? *t < hit : *t < first)) first = *t, first_i = i;
  }
  if (first_i >= 0) {
    hit = first;
    const Primitive& p = impl_->primitives[static_cast<std::size_t>(first_i)];
    contact = contactWith(p, from + hit * delta, (-1 / length) * delta, impl_->idOf(p.building));
  }
  if (!contact) return out;
  out.free = false;
  out.fraction = std::clamp(hit - config_.contact_margin / length, 0.0, 1.0);
  out.reached = from + out.fraction * delta;
  out.contact = std::move(contact);
  return out;
}

}  // namespace fsd::sim
