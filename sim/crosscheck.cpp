#include "sim/crosscheck.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <unordered_map>

#include "core/minimize.h"
#include "core/random.h"
#include "core/text.h"
#include "sim/clearance.h"
#include "sim/simulator.h"
#include "worlds/world.h"

namespace fsd::sim {

using worlds::Primitive;
using worlds::PrimitiveKind;
using worlds::Vec3;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

const FuzzConfig& checked(const FuzzConfig& config) {
  if (const auto p = findProblem(config)) throwRangeProblem("fuzz", *p);
  return config;
}
// A start must be this much clearer than the radius, of buildings and the ground, so that no
// allowance of the shape model makes it an overlap.
constexpr double kStartGap = 0.05;
// How far above the tallest primitive random starts go.
constexpr double kAboveTop = 20;

std::string v3(Vec3 p) {
  return format("(%.4f, %.4f, %.4f)", p.x, p.y, p.z);
}

// The shortest text that reads back as the same double, for the inputs of a reproduction.
std::string exactText(double x) {
  for (int digits = 6; digits < 17; ++digits) {
    const std::string s = format("%.*g", digits, x);
    if (std::strtod(s.c_str(), nullptr) == x) return s;
  }
  return format("%.17g", x);
}
std::string e3(Vec3 p) {
  return "(" + exactText(p.x) + ", " + exactText(p.y) + ", " + exactText(p.z) + ")";
}

std::string idOf(const worlds::World& world, int building) {
  if (building < 0 || building >= static_cast<int>(world.buildings.size())) return "?";
  return world.buildings[static_cast<std::size_t>(building)].id;
}

// The primitive in words and numbers, enough to rebuild it.
std::string describe(const Primitive& p, const worlds::World& world) {
  std::string s = format("%s %s of building \"%s\" (#%d) centre %s", worlds::toString(p.kind),
                         worlds::toString(p.role), idOf(world, p.building).c_str(), p.building,
                         v3(p.center).c_str());
  switch (p.kind) {
    case PrimitiveKind::Box:
      s += format(" half %s yaw %.4f deg", v3(p.half).c_str(), worlds::radToDeg(p.yaw));
      break;
    case PrimitiveKind::Cylinder:
      s += format(" radius %.4f half_height %.4f", p.radius, p.half_height);
      break;
    case PrimitiveKind::Sphere: s += format(" radius %.4f", p.radius); break;
    case PrimitiveKind::Frustum:
      if (p.round) {
        s += format(" round bottom_radius %.4f top_radius %.4f height %.4f", p.bottom_radius,
                    p.top_radius, p.height);
      } else {
        s += format(" bottom_half (%.4f, %.4f) top_half (%.4f, %.4f) height %.4f yaw %.4f deg",
                    p.bottom_half.x, p.bottom_half.y, p.top_half.x, p.top_half.y, p.height,
                    worlds::radToDeg(p.yaw));
      }
      break;
  }
  return s;
}

// The gradient of the signed distance: the outward normal at (or direction away from) the
// surface, by central differences.
Vec3 gradient(const Primitive& p, Vec3 q) {
  constexpr double h = 1e-5;
  const double gx = worlds::signedDistance(p, {q.x + h, q.y, q.z}) -
                    worlds::signedDistance(p, {q.x - h, q.y, q.z});
  const double gy = worlds::signedDistance(p, {q.x, q.y + h, q.z}) -
                    worlds::signedDistance(p, {q.x, q.y - h, q.z});
  const double gz = worlds::signedDistance(p, {q.x, q.y, q.z + h}) -
                    worlds::signedDistance(p, {q.x, q.y, q.z - h});
  return {gx / (2 * h), gy / (2 * h), gz / (2 * h)};
}

double aabbGap(const worlds::Aabb& u, const worlds::Aabb& v) {
  const double dx = std::max({u.min.x - v.max.x, v.min.x - u.max.x, 0.0});
  const double dy = std::max({u.min.y - v.max.y, v.min.y - u.max.y, 0.0});
  const double dz = std::max({u.min.z - v.max.z, v.min.z - u.max.z, 0.0});
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

worlds::Aabb segmentBox(Vec3 a, Vec3 b) {
  return {{std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)},
          {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}};
}

// The least distance from one primitive to the segment a-b and where (t in [0, 1]): the distance
// to a convex set is convex along a line, so a golden-section search finds it (to 1e-5 m).
double segmentDistance(const Primitive& p, Vec3 a, Vec3 b, double* t_at) {
  const Vec3 d = b - a;
  const double length = norm(d);
  auto f = [&](double t) { return worlds::distance(p, a + d * t); };
  double best_t = 0, best = f(0);
  if (const double fe = f(1); fe < best) best = fe, best_t = 1;
  if (length > 1e-5) {
    const auto [t, ft] = goldenSectionMin(f, 0.0, 1.0, length, 1e-5);
    if (ft < best) best = ft, best_t = t;
  }
  if (t_at) *t_at = best_t;
  return best;
}

// Where the ray o + t r meets the box, [t0, t1]; t0 > t1 when it misses.
std::pair<double, double> slab(const worlds::Aabb& b, Vec3 o, Vec3 r) {
  double t0 = 0, t1 = kInf;
  const double lo[3] = {b.min.x, b.min.y, b.min.z}, hi[3] = {b.max.x, b.max.y, b.max.z};
  const double oo[3] = {o.x, o.y, o.z}, rr[3] = {r.x, r.y, r.z};
  for (int k = 0; k < 3; ++k) {
    if (rr[k] == 0) {
      if (oo[k] < lo[k] || oo[k] > hi[k]) return {1, 0};
      continue;
    }
    const double ta = (lo[k] - oo[k]) / rr[k], tb = (hi[k] - oo[k]) / rr[k];
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
  }
  return {t0, t1};
}

}  // namespace

std::optional<RangeProblem> findProblem(const FuzzConfig& c) {
  if (auto p = rangeProblem("moves", static_cast<double>(c.moves), 0, 1e9, "moves")) return p;
  if (auto p = rangeProblem("near_fraction", c.near_fraction, 0, 1, "(a fraction)")) return p;
  if (auto p = rangeProblem("near_m", c.near_m, 0, 100, "metres")) return p;
  if (auto p = rangeProblem("depth_every", c.depth_every, 0, 1e6, "moves")) return p;
  if (auto p = rangeProblem("depth_pitch_min_deg", c.depth_pitch_min_deg, -90, 90, "degrees")) {
    return p;
  }
  if (auto p = rangeProblem("depth_pitch_max_deg", c.depth_pitch_max_deg, -90, 90, "degrees")) {
    return p;
  }
  if (auto p = rangeProblem("move_tol_m", c.move_tol_m, 0, 1, "metres")) return p;
  if (auto p = rangeProblem("depth_grazing_deg", c.depth_grazing_deg, 0, 90, "degrees")) return p;
  if (auto p =
          rangeProblem("depth_graze_run_voxels", c.depth_graze_run_voxels, 0, 1000, "voxels")) {
    return p;
  }
  if (auto p = rangeProblem("depth_clip_m", c.depth_clip_m, 0, 1, "metres")) return p;
  return rangeProblem("max_reported", c.max_reported, 0, 1e9, "lines");
}

struct CrossCheck::Impl {
  const Simulator& sim;
  FuzzConfig config;
  ClearanceIndex exact;
  std::vector<worlds::Aabb> bounds;
  std::vector<std::vector<int>> by_building;  // exact primitives per building of the world
  std::unordered_map<std::string, int> building_index;
  double radius, margin, hull_margin, voxel;

  Impl(const Simulator& s, std::vector<Primitive> prims, const FuzzConfig& c)
      : sim(s),
        config(checked(c)),
        exact(std::move(prims)),
        radius(s.config().collision.uav_radius),
        margin(s.config().collision.contact_margin),
        hull_margin(s.config().collision.hull_margin),
        voxel(s.config().occupancy.resolution_m) {
    const auto& world = sim.world();
    by_building.resize(world.buildings.size());
    for (std::size_t i = 0; i < world.buildings.size(); ++i) {
      building_index[world.buildings[i].id] = static_cast<int>(i);
    }
    const auto& ps = exact.primitives();
    for (std::size_t i = 0; i < ps.size(); ++i) {
      bounds.push_back(worlds::boundsOf(ps[i]));
      const int b = ps[i].building;
      if (b >= 0 && b < static_cast<int>(by_building.size())) {
        by_building[static_cast<std::size_t>(b)].push_back(static_cast<int>(i));
      }
    }
  }

  double tolerance(const Primitive& p) const {
    double model = 0;
    if (config.bullet_allowances) {
      switch (p.kind) {
        case PrimitiveKind::Box:
        case PrimitiveKind::Cylinder: model = (std::sqrt(3.0) - 1) * kBulletConvexMargin; break;
        case PrimitiveKind::Sphere: break;
        case PrimitiveKind::Frustum:
          model = hull_margin;
          if (p.round) {
            const double r = std::max(p.bottom_radius, p.top_radius);
            model = std::max(model, r * (1 - std::cos(worlds::kPi / kBulletHullSegments)));
          }
          break;
      }
    }
    return config.move_tol_m + model;
  }

  // The ray o + t r, t in [0, t_end], runs alongside a primitive it does not enter, within a
  // voxel of it, for more than depth_graze_run_voxels voxels of its length.
  bool runsAlongside(Vec3 o, Vec3 r, double t_end, const std::vector<int>& near) const {
    const auto& ps = exact.primitives();
    const Vec3 end = o + r * t_end;
    const worlds::Aabb seg = segmentBox(o, end);
    const double length = norm(r) * t_end, run = config.depth_graze_run_voxels * voxel;
    if (length <= run) return false;
    for (int i : near) {
      if (aabbGap(bounds[static_cast<std::size_t>(i)], seg) > voxel) continue;
      const Primitive& p = ps[static_cast<std::size_t>(i)];
      double t = 0;
      const double d = segmentDistance(p, o, end, &t);
      if (!(d > 0 && d <= voxel)) continue;
      // The distance is convex along the ray: bisect each side for where it reaches a voxel.
      auto within = [&](double s) { return worlds::distance(p, o + (end - o) * s) <= voxel; };
      auto edge = [&](double inside, double outside) {
        if (within(outside)) return outside;
        for (int k = 0; k < 40; ++k) {
          const double mid = 0.5 * (inside + outside);
          (within(mid) ? inside : outside) = mid;
        }
        return inside;
      };
      if ((edge(t, 1) - edge(t, 0)) * length > run) return true;
    }
    return false;
  }

  // The ray enters p at t_hit and goes no deeper than depth_clip_m inside it within the next
  // two voxels of its length (the signed distance is convex along a line: a golden-section
  // search finds its least value).
  bool clips(const Primitive& p, Vec3 o, Vec3 r, double t_hit) const {
    const double span = 2 * voxel / norm(r);
    auto f = [&](double t) { return worlds::signedDistance(p, o + r * t); };
    const double least = goldenSectionMin(f, t_hit, t_hit + span, norm(r), 1e-6).second;
    return std::min(least, f(t_hit + span)) > -config.depth_clip_m;
  }

  void disagree(FuzzReport& report, const std::string& kind, std::string what) const {
    ++report.disagreement_count;
    ++report.by_kind[kind];
    if (static_cast<long long>(report.disagreements.size()) < config.max_reported) {
      report.disagreements.push_back({kind, std::move(what)});
    }
  }

  std::string moveText(Vec3 from, Vec3 to, const MoveCheck& m) const {
    std::string s =
        format("move %s -> %s (%.4f m)", e3(from).c_str(), e3(to).c_str(), norm(to - from));
    if (m.free) return s + " free";
    s += format(" blocked at fraction %.6f, reached %s", m.fraction, v3(m.reached).c_str());
    if (m.contact) {
      s += format(", contact %s normal %s \"%s\"", v3(m.contact->point).c_str(),
                  v3(m.contact->normal).c_str(), m.contact->building.c_str());
    }
    return s;
  }

  // The segment a-b keeps the radius from every primitive and the ground (each within its
  // tolerance); otherwise a disagreement of `kind`.
  void checkClear(Vec3 a, Vec3 b, const std::string& kind, const std::string& head,
                  FuzzReport& report) const {
    const double ground_gap = std::min(a.z, b.z) - radius;
    report.min_free_gap_m = std::min(report.min_free_gap_m, ground_gap);
    if (ground_gap < -config.move_tol_m) {
      disagree(report, kind,
               head + format("; the segment dips to z %.6f, gap to the ground %.6f m (radius %.3f, "
                             "tolerance %.4f)",
                             std::min(a.z, b.z), ground_gap, radius, config.move_tol_m));
    }
    const double least = exact.segmentClearance(a, b, radius + 1);
    report.min_free_gap_m = std::min(report.min_free_gap_m, least - radius);
    if (least >= radius - config.move_tol_m) return;
    // Below the radius: which primitive, and is it within that primitive's tolerance?
    const worlds::Aabb seg = segmentBox(a, b);
    const auto& ps = exact.primitives();
    double worst = 0, worst_d = 0, worst_t = 0;
    int worst_i = -1;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (aabbGap(bounds[i], seg) >= radius) continue;
      double t = 0;
      const double d = segmentDistance(ps[i], a, b, &t);
      const double over = (radius - tolerance(ps[i])) - d;
      if (over > worst) worst = over, worst_i = static_cast<int>(i), worst_d = d, worst_t = t;
    }
    if (worst_i < 0) return;
    const Primitive& p = ps[static_cast<std::size_t>(worst_i)];
    disagree(report, kind,
             head + format("; exact distance %.6f m at t %.4f %s to %s; radius %.3f, allowed "
                           ">= %.6f (tolerance %.4f)",
                           worst_d, worst_t, v3(a + (b - a) * worst_t).c_str(),
                           describe(p, sim.world()).c_str(), radius, radius - tolerance(p),
                           tolerance(p)));
  }

  void checkBlocked(Vec3 from, Vec3 to, const MoveCheck& m, FuzzReport& report) const {
    const std::string head = moveText(from, to, m);
    const Vec3 d = to - from;
    const double length = norm(d);
    // The part flown must be clear like a free move.
    checkClear(from, m.reached, "flown_too_close", head, report);
    // The sphere where Bullet stopped it: the margin back on. A fraction of 0 may have been
    // clamped (the contact within the margin of the start): the whole first margin is searched.
    const double t_margin = length > 0 ? std::min(1.0, margin / length) : 0;
    const bool clamped = m.fraction <= 0;
    const double t_stop = clamped ? 0 : std::min(1.0, m.fraction + t_margin);
    const Vec3 stop = from + d * t_stop;
    const Vec3 stop_end = clamped ? from + d * t_margin : stop;
    int pi = -1;
    double building_gap = kInf;
    if (clamped) {
      const double c = exact.segmentClearance(stop, stop_end, radius + 1, nullptr, &pi);
      building_gap = c - radius;
    } else {
      building_gap = exact.nearest(stop, &pi) - radius;
    }
    const double ground_gap = std::min(stop.z, stop_end.z) - radius;
    report.max_blocked_gap_m =
        std::max(report.max_blocked_gap_m, std::min(building_gap, ground_gap));
    const Primitive* near_p = pi >= 0 ? &exact.primitives()[static_cast<std::size_t>(pi)] : nullptr;
    const double building_tol = near_p ? tolerance(*near_p) : config.move_tol_m;
    const bool touches_building = near_p && building_gap <= building_tol;
    const bool touches_ground = ground_gap <= config.move_tol_m;
    const std::string nearest =
        near_p ? format("nearest %s at gap %.6f m (tolerance %.4f)",
                        describe(*near_p, sim.world()).c_str(), building_gap, building_tol)
               : std::string("no building within a metre");
    if (!touches_building && !touches_ground) {
      const std::string where = clamped ? v3(stop) + " .. " + v3(stop_end) : v3(stop);
      disagree(report, "blocked_no_touch",
               head + format("; the sphere at %s touches nothing: %s; ground gap %.6f m",
                             where.c_str(), nearest.c_str(), ground_gap));
      return;
    }
    if (!m.contact) {
      disagree(report, "contact_off_surface", head + "; blocked without a contact");
      return;
    }
    const Contact& c = *m.contact;
    double tol = config.move_tol_m;
    std::string what = "the ground";
    if (c.building == worlds::kGroundId) {
      if (!touches_ground || std::abs(c.point.z) > tol) {
        disagree(report, "contact_off_surface",
                 head + format("; names the ground, whose gap is %.6f m, at contact z %.6f; %s",
                               ground_gap, c.point.z, nearest.c_str()));
        return;
      }
    } else {
      const auto found = building_index.find(c.building);
      if (found == building_index.end()) {
        disagree(report, "contact_off_surface", head + "; names no building of the world");
        return;
      }
      // On the surface of one of the named building's primitives, within that one's tolerance.
      const auto& ps = exact.primitives();
      double best_over = kInf, best_sd = 0;
      int best_i = -1;
      for (int i : by_building[static_cast<std::size_t>(found->second)]) {
        const Primitive& p = ps[static_cast<std::size_t>(i)];
        const double sd = worlds::signedDistance(p, c.point);
        const double over = std::abs(sd) - tolerance(p);
        if (over < best_over) best_over = over, best_sd = sd, best_i = i;
      }
      if (best_i < 0) {
        disagree(report, "contact_off_surface",
                 head + format("; building \"%s\" has no primitives", c.building.c_str()));
        return;
      }
      const Primitive& p = ps[static_cast<std::size_t>(best_i)];
      tol = tolerance(p);
      what = describe(p, sim.world());
      if (best_over > 0) {
        disagree(report, "contact_off_surface",
                 head + format("; the contact is %.6f m from the surface of the nearest primitive "
                               "of \"%s\", %s (tolerance %.4f)",
                               best_sd, c.building.c_str(), what.c_str(), tol));
        return;
      }
    }
    // A radius from the sphere's centre (unless the stop is uncertain: clamped at the start).
    if (clamped) return;
    const double reach = norm(c.point - stop);
    if (std::abs(reach - radius) > tol) {
      disagree(report, "contact_off_sphere",
               head + format("; the contact is %.6f m from the sphere's centre %s, not the radius "
                             "%.3f (tolerance %.4f); %s",
                             reach, v3(stop).c_str(), radius, tol, what.c_str()));
    }
  }
};

CrossCheck::CrossCheck(const Simulator& sim, const FuzzConfig& config)
    : CrossCheck(sim, sim.primitives(), config) {}

CrossCheck::CrossCheck(const Simulator& sim, std::vector<Primitive> exact, const FuzzConfig& config)
    : impl_(std::make_unique<Impl>(sim, std::move(exact), config)) {}

CrossCheck::~CrossCheck() = default;

double CrossCheck::toleranceOf(const Primitive& p) const {
  return impl_->tolerance(p);
}

const std::vector<Primitive>& CrossCheck::exact() const {
  return impl_->exact.primitives();
}

MoveCheck CrossCheck::move(Vec3 from, Vec3 to, FuzzReport& report) const {
  const Impl& I = *impl_;
  const MoveCheck m = I.sim.checkMove(from, to);
  ++report.moves;
  if (I.exact.clearance(to) - I.radius <= I.config.near_m) ++report.near;
  if (m.free) {
    ++report.free;
    I.checkClear(from, to, "free_too_close", I.moveText(from, to, m), report);
  } else {
    ++report.blocked;
    I.checkBlocked(from, to, m, report);
  }
  return m;
}

void CrossCheck::depth(const worlds::Pose& pose, const worlds::CameraConfig& config,
                       FuzzReport& report) const {
  const Impl& I = *impl_;
  const worlds::Camera camera(config);
  const DepthImage img = I.sim.castDepthImage(pose, config);
  ++report.images;
  const Vec3 o = pose.position;
  const double max_range = config.max_range;
  // Only primitives within reach of the longest ray (a corner pixel's).
  double longest = 0;
  for (int v : {0, camera.height() - 1}) {
    for (int u : {0, camera.width() - 1})
      longest = std::max(longest, norm(camera.pixelRay(pose, u, v)));
  }
  const worlds::Aabb eye{o, o};
  std::vector<int> near;
  const auto& ps = I.exact.primitives();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    if (aabbGap(I.bounds[i], eye) <= max_range * longest) near.push_back(static_cast<int>(i));
  }
  const double cos_grazing = std::cos(worlds::degToRad(I.config.depth_grazing_deg));
  long long bad = 0;
  double worst_excess = 0;
  std::string worst;
  for (int v = 0; v < img.height; ++v) {
    for (int u = 0; u < img.width; ++u) {
      const Vec3 r = camera.pixelRay(pose, u, v);
      double best = max_range;
      int hit = -2;  // -2 nothing, -1 the ground
      if (r.z < 0 && std::max(0.0, o.z) / -r.z < best) best = std::max(0.0, o.z) / -r.z, hit = -1;
      for (int i : near) {
        const auto span = slab(I.bounds[static_cast<std::size_t>(i)], o, r);
        if (span.first > span.second || span.first >= best) continue;
        const auto t = worlds::intersectRay(ps[static_cast<std::size_t>(i)], o, r, best);
        if (t && *t < best) best = *t, hit = i;
      }
      // The incidence on what the exact ray hits (nothing hit: one voxel).
      double cos_in = 1;
      if (hit == -1) {
        cos_in = std::abs(r.z) / norm(r);
      } else if (hit >= 0) {
        const Vec3 n = normalized(gradient(ps[static_cast<std::size_t>(hit)], o + r * best));
        cos_in = norm(n) > 0.5 ? std::abs(dot(n, r)) / norm(r) : 1;
      }
      const double simulated = img.at(u, v);
      const double error = simulated - best;
      // A voxel over the cosine (capped at the grazing angle), plus float rounding of the image.
      const double tol = I.voxel / std::max(cos_in, cos_grazing) + 1e-5 * best;
      // Grazing: obliquely met, or (looked at only when the pixel disagrees) running alongside
      // a surface it misses, or clipping the edge or corner of what it hits.
      bool grazing = cos_in < cos_grazing;
      if (!grazing && std::abs(error) > tol) grazing = I.runsAlongside(o, r, best, near);
      auto clip = [&] {
        return hit >= 0 && I.clips(ps[static_cast<std::size_t>(hit)], o, r, best);
      };
      if (!grazing && std::abs(error) > tol && clip()) grazing = true;
      if (grazing) {
        ++report.grazing;
        // A phantom in front is allowed, a leak through is not, unless the ray only clips.
        if (error <= tol || clip()) continue;
      } else {
        ++report.rays;
        report.max_depth_error_m = std::max(report.max_depth_error_m, std::abs(error));
        if (std::abs(error) <= tol) continue;
      }
      ++bad;
      if (std::abs(error) - tol > worst_excess) {
        worst_excess = std::abs(error) - tol;
        const std::string what =
            hit >= 0 ? describe(ps[static_cast<std::size_t>(hit)], I.sim.world())
                     : std::string(hit == -1 ? "the ground" : "nothing within max_range");
        worst = format(
            "pixel (%d, %d) ray %s: simulated %.6f m, exact %.6f m on %s, incidence "
            "%.2f deg%s, tolerance %.4f m",
            u, v, v3(r).c_str(), simulated, best, what.c_str(),
            worlds::radToDeg(std::acos(std::min(1.0, cos_in))),
            grazing ? " (grazing: deeper than exact)" : "", tol);
      }
    }
  }
  report.depth_pixels_off += bad;
  if (bad > 0) {
    I.disagree(
        report, "depth",
        format("pose %s yaw %s rad (%.4f deg) pitch %s deg, camera %dx%d fov %s deg max_range "
               "%s m, voxel %s m: %lld of %d pixels off; worst ",
               e3(o).c_str(), exactText(pose.yaw).c_str(), worlds::radToDeg(pose.yaw),
               exactText(config.pitch_deg).c_str(), config.width, config.height,
               exactText(config.fov_deg).c_str(), exactText(max_range).c_str(),
               exactText(I.voxel).c_str(), bad, img.width * img.height) +
            worst);
  }
}

namespace {

struct Fuzzer {
  const FuzzConfig& config;
  const ClearanceIndex& exact;
  Rng rng;
  double radius;
  worlds::Bounds box;
  double z_top;
  std::vector<std::vector<int>> targets;  // primitives of each building that has some

  Fuzzer(const Simulator& s, const FuzzConfig& c, const ClearanceIndex& e)
      : config(c),
        exact(e),
        rng(mixSeed(c.seed, 17)),
        radius(s.config().collision.uav_radius),
        box(s.world().bounds) {
    const auto& ps = exact.primitives();
    double top = 0;
    std::vector<std::vector<int>> per(s.world().buildings.size());
    for (std::size_t i = 0; i < ps.size(); ++i) {
      top = std::max(top, worlds::boundsOf(ps[i]).max.z);
      const int b = ps[i].building;
      if (b >= 0 && b < static_cast<int>(per.size()))
        per[static_cast<std::size_t>(b)].push_back(static_cast<int>(i));
    }
    for (auto& list : per) {
      if (!list.empty()) targets.push_back(std::move(list));
    }
    z_top = std::max(radius + kStartGap + 1, std::min(box.max.z, top + kAboveTop));
  }

  bool inBox(Vec3 p) const {
    return p.x >= box.min.x && p.x <= box.max.x && p.y >= box.min.y && p.y <= box.max.y &&
           p.z <= box.max.z;
  }
  bool validStart(Vec3 p) const {
    return inBox(p) && p.z >= radius + kStartGap && exact.clearance(p) >= radius + kStartGap;
  }

  // A step like an action's (3, 6 or 9 m along a heading, 3 m up or down) or in any direction
  // (0.5-12 m); `yaw` receives a heading for the camera.
  Vec3 drawStep(double* yaw) {
    *yaw = rng.uniform(-worlds::kPi, worlds::kPi);
    if (rng.chance(0.5)) {
      const int k = rng.integer(0, 3);
      if (k < 3) {
        const double length = 3.0 * (k + 1);
        return {length * std::cos(*yaw), length * std::sin(*yaw), 0};
      }
      return {0, 0, rng.chance(0.5) ? 3.0 : -3.0};
    }
    const double z = rng.uniform(-1, 1), phi = rng.uniform(-worlds::kPi, worlds::kPi);
    const double s = std::sqrt(std::max(0.0, 1 - z * z)), length = rng.uniform(0.5, 12);
    if (s > 0.1) *yaw = phi;
    return {length * s * std::cos(phi), length * s * std::sin(phi), length * z};
  }

  struct Move {
    Vec3 from, to;
    double yaw = 0;
  };

  Move randomMove() {
    Move m;
    for (int tries = 0; tries < 1000; ++tries) {
      m.from = {rng.uniform(box.min.x, box.max.x), rng.uniform(box.min.y, box.max.y),
                rng.uniform(radius + kStartGap, z_top)};
      if (validStart(m.from)) break;
    }
    m.to = m.from + drawStep(&m.yaw);
    return m;
  }

  // A move ending with the sphere's gap to a primitive's surface in [-radius, near_m].
  bool nearMove(Move* m) {
    const auto& ps = exact.primitives();
    for (int target = 0; target < 20; ++target) {
      const auto& list =
          targets[static_cast<std::size_t>(rng.integer(0, static_cast<int>(targets.size()) - 1))];
      const Primitive& p = ps[static_cast<std::size_t>(
          list[static_cast<std::size_t>(rng.integer(0, static_cast<int>(list.size()) - 1))])];
      const worlds::Aabb b = worlds::boundsOf(p);
      const Vec3 q{rng.uniform(b.min.x - 1, b.max.x + 1), rng.uniform(b.min.y - 1, b.max.y + 1),
                   rng.uniform(std::max(0.0, b.min.z - 1), b.max.z + 1)};
      const Vec3 g = gradient(p, q);
      if (!(norm(g) > 0.5)) continue;
      const Vec3 n = normalized(g);
      const Vec3 surface = q - worlds::signedDistance(p, q) * n;
      const double gap = rng.uniform(-radius, config.near_m);
      const Vec3 end = surface + (radius + gap) * n;
      if (end.z < 0.1 || !inBox(end)) continue;
      for (int tries = 0; tries < 8; ++tries) {
        double yaw = 0;
        const Vec3 step = drawStep(&yaw);
        // Starts 3-9 m away for the action-like steps; arbitrary steps keep their length.
        const Vec3 from = end - step;
        if (!validStart(from)) continue;
        m->from = from;
        m->to = end;
        m->yaw = yaw;
        return true;
      }
    }
    return false;
  }
};

}  // namespace

FuzzReport fuzzWorld(const Simulator& sim, const FuzzConfig& config,
                     const std::function<void(long long, long long)>& progress) {
  return fuzzWorld(sim, sim.primitives(), config, progress);
}

FuzzReport fuzzWorld(const Simulator& sim, std::vector<Primitive> exact, const FuzzConfig& config,
                     const std::function<void(long long, long long)>& progress) {
  const auto started = std::chrono::steady_clock::now();
  FuzzReport report;
  const CrossCheck check(sim, std::move(exact), config);
  const ClearanceIndex index(check.exact());
  Fuzzer fuzz(sim, config, index);
  const long long every = std::max(1LL, config.moves / 100);
  for (long long i = 0; i < config.moves; ++i) {
    Fuzzer::Move m;
    const bool near = !fuzz.targets.empty() && fuzz.rng.chance(config.near_fraction);
    if (!near || !fuzz.nearMove(&m)) m = fuzz.randomMove();
    const MoveCheck result = check.move(m.from, m.to, report);
    if (config.depth_every > 0 && (i + 1) % config.depth_every == 0) {
      worlds::CameraConfig camera = config.depth_camera;
      camera.pitch_deg = fuzz.rng.uniform(config.depth_pitch_min_deg, config.depth_pitch_max_deg);
      check.depth({result.reached, m.yaw}, camera, report);
    }
    if (progress && ((i + 1) % every == 0 || i + 1 == config.moves)) progress(i + 1, config.moves);
  }
  report.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return report;
}

std::string fuzzReportText(const FuzzReport& r, int lines) {
  auto gap = [](double g) { return std::isfinite(g) ? format("%.4f m", g) : std::string("none"); };
  std::string s = format(
      "%lld moves (%lld free, %lld blocked, %lld ending near a surface), %lld depth "
      "images: %lld pixels compared, %lld grazing, %lld off, max depth error %.4f m; least free "
      "gap %s, largest blocked gap %s; %.1f s\n",
      r.moves, r.free, r.blocked, r.near, r.images, r.rays, r.grazing, r.depth_pixels_off,
      r.max_depth_error_m, gap(r.min_free_gap_m).c_str(), gap(r.max_blocked_gap_m).c_str(),
      r.wall_time_s);
  if (r.disagreement_count == 0) return s + "no disagreements\n";
  s += format("%lld disagreements:", r.disagreement_count);
  for (const auto& [kind, n] : r.by_kind) s += format(" %s %lld", kind.c_str(), n);
  s += "\n";
  long long shown = 0;
  for (const auto& d : r.disagreements) {
    if (shown >= lines) break;
    s += d.kind + ": " + d.what + "\n";
    ++shown;
  }
  if (shown < r.disagreement_count) s += format("(%lld more)\n", r.disagreement_count - shown);
  return s;
}

}  // namespace fsd::sim
