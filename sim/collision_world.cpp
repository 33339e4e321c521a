#include "sim/collision_world.h"

#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "worlds/world.h"

namespace fsd::sim {

using worlds::Primitive;
using worlds::PrimitiveKind;
using worlds::Vec3;

namespace {
btVector3 bt(Vec3 v) {
  return btVector3(btScalar(v.x), btScalar(v.y), btScalar(v.z));
}
Vec3 vec(const btVector3& v) {
  return {v.x(), v.y(), v.z()};
}

btTransform placement(Vec3 origin, double yaw) {
  btTransform t;
  t.setIdentity();
  t.setOrigin(bt(origin));
  t.setRotation(btQuaternion(btVector3(0, 0, 1), btScalar(yaw)));
  return t;
}

// The deepest penetration of the query sphere among the contacts Bullet reports.
struct DeepestContact : btCollisionWorld::ContactResultCallback {
  const btCollisionObject* self = nullptr;
  double depth = 0;  // most negative distance seen
  btVector3 point, normal;
  int building = -1;

  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper* a, int, int,
                           const btCollisionObjectWrapper* b, int, int) override {
    const double d = cp.getDistance();
    if (d >= 0 || d >= depth) return 0;
    depth = d;
    // m_normalWorldOnB points from B towards A; we want it pointing at the UAV.
    const bool self_is_a = a->getCollisionObject() == self;
    const btCollisionObject* other = self_is_a ? b->getCollisionObject() : a->getCollisionObject();
    normal = self_is_a ? cp.m_normalWorldOnB : -cp.m_normalWorldOnB;
    point = self_is_a ? cp.getPositionWorldOnB() : cp.getPositionWorldOnA();
    building = other->getUserIndex();
    return 0;
  }
};
}  // namespace

struct CollisionWorld::Impl {
  btDefaultCollisionConfiguration configuration;
  btCollisionDispatcher dispatcher{&configuration};
  btDbvtBroadphase broadphase;
  btCollisionWorld world{&dispatcher, &broadphase, &configuration};
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btCollisionObject>> objects;
  std::vector<std::string> building_ids;
  btSphereShape uav;
  btCollisionObject probe;

  explicit Impl(double radius) : uav(btScalar(radius)) { probe.setCollisionShape(&uav); }
  ~Impl() {
    for (auto& o : objects) world.removeCollisionObject(o.get());
  }

  void add(const Primitive& p, double hull_margin) {
    std::unique_ptr<btCollisionShape> shape;
    btTransform where;
    switch (p.kind) {
      case PrimitiveKind::Box:
        shape = std::make_unique<btBoxShape>(bt(p.half));
        where = placement(p.center, p.yaw);
        break;
      case PrimitiveKind::Cylinder:
        shape = std::make_unique<btCylinderShapeZ>(
            btVector3(btScalar(p.radius), btScalar(p.radius), btScalar(p.half_height)));
        where = placement(p.center, 0);
        break;
      case PrimitiveKind::Sphere:
        shape = std::make_unique<btSphereShape>(btScalar(p.radius));
        where = placement(p.center, 0);
        break;
      case PrimitiveKind::Frustum: {
        auto hull = std::make_unique<btConvexHullShape>();
        for (Vec3 q : worlds::hullPoints(p)) hull->addPoint(bt(q - p.center), false);
        hull->recalcLocalAabb();
        hull->setMargin(btScalar(hull_margin));
        shape = std::move(hull);
        where = placement(p.center, 0);
        break;
      }
    }
    auto object = std::make_unique<btCollisionObject>();
    object->setCollisionShape(shape.get());
    object->setWorldTransform(where);
    object->setUserIndex(p.building);
    world.addCollisionObject(object.get());
    shapes.push_back(std::move(shape));
    objects.push_back(std::move(object));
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
  impl_ = std::make_unique<Impl>(config_.uav_radius);
  for (const auto& b : world.buildings) impl_->building_ids.push_back(b.id);
  for (const Primitive& p : primitives) impl_->add(p, config_.hull_margin);
  impl_->world.updateAabbs();
}

CollisionWorld::~CollisionWorld() = default;

std::optional<Contact> CollisionWorld::overlap(Vec3 p) const {
  const double r = config_.uav_radius;
  std::optional<Contact> best;
  double best_depth = 0;
  // The ground is the exact plane z = 0, not a Bullet shape: a huge plane's triangles lose
  // precision, and the analytic test costs nothing.
  if (p.z - r < 0) {
    best = Contact{{p.x, p.y, 0}, {0, 0, 1}, worlds::kGroundId};
    best_depth = p.z - r;
  }
  // Most queries are in open air: when no building's bounds touch the sphere's box, skip
  // Bullet's narrow phase (contactTest builds a collision algorithm per pair it meets).
  struct AnyBounds : btBroadphaseAabbCallback {
    bool any = false;
    bool process(const btBroadphaseProxy*) override {
      any = true;
      return false;
    }
  } bounds;
  const btVector3 ext(btScalar(r) + 0.01f, btScalar(r) + 0.01f, btScalar(r) + 0.01f);
  impl_->broadphase.aabbTest(bt(p) - ext, bt(p) + ext, bounds);
  if (!bounds.any) return best;
  impl_->probe.setWorldTransform(placement(p, 0));
  DeepestContact cb;
  cb.self = &impl_->probe;
  impl_->world.contactTest(&impl_->probe, cb);
  if (cb.building >= 0 && cb.depth < best_depth) {
    best = Contact{vec(cb.point), normalized(vec(cb.normal)), impl_->idOf(cb.building)};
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
  double hit = std::numeric_limits<double>::infinity();
  std::optional<Contact> contact;
  if (to.z < r) {
    const double t = (from.z - r) / (from.z - to.z);
    hit = t;
    const Vec3 c = from + t * delta;
    contact = Contact{{c.x, c.y, 0}, {0, 0, 1}, worlds::kGroundId};
  }
  btCollisionWorld::ClosestConvexResultCallback cb(bt(from), bt(to));
  impl_->world.convexSweepTest(&impl_->uav, placement(from, 0), placement(to, 0), cb);
  if (cb.hasHit() && cb.m_closestHitFraction < hit) {
    hit = cb.m_closestHitFraction;
    Vec3 n = normalized(vec(cb.m_hitNormalWorld));
    if (dot(n, delta) > 0) n = -n;  // towards the UAV, whichever way Bullet reports it
    contact =
        Contact{vec(cb.m_hitPointWorld), n, impl_->idOf(cb.m_hitCollisionObject->getUserIndex())};
  }
  if (!contact) return out;
  out.free = false;
  out.fraction = std::clamp(hit - config_.contact_margin / length, 0.0, 1.0);
  out.reached = from + out.fraction * delta;
  out.contact = std::move(contact);
  return out;
}

}  // namespace fsd::sim
