#include "instructions/landmarks.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "worlds/describe.h"

namespace fsd::instructions {

using worlds::Vec3;

namespace {

double xyDistance(Vec3 a, Vec3 b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

bool contains(const std::vector<int>& v, int x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

}  // namespace

Landmarks::Landmarks(const sim::Simulator& sim, LandmarkConfig config)
    : sim_(sim), config_(config) {
  const auto& buildings = sim.world().buildings;
  descriptions_.reserve(buildings.size());
  primitives_.resize(buildings.size());
  anchors_.reserve(buildings.size());
  for (const auto& b : buildings) {
    descriptions_.push_back(worlds::describe(b));
    anchors_.push_back({b.center.x, b.center.y, b.height / 2});
  }
  const auto& prims = sim.primitives();
  for (std::size_t i = 0; i < prims.size(); ++i) {
    const int b = prims[i].building;
    if (b >= 0 && static_cast<std::size_t>(b) < primitives_.size()) {
      primitives_[static_cast<std::size_t>(b)].push_back(static_cast<int>(i));
    }
  }
}

double Landmarks::distanceTo(int building, Vec3 p) const {
  double d = std::numeric_limits<double>::infinity();
  for (int i : primitives_[static_cast<std::size_t>(building)]) {
    d = std::min(d, worlds::distance(sim_.primitives()[static_cast<std::size_t>(i)], p));
  }
  return d;
}

bool Landmarks::visible(Vec3 eye, int building) const {
  const auto& b = sim_.world().buildings[static_cast<std::size_t>(building)];
  // Two aims: the body at the eye's height (or mid-height when lower) and near the top.
  const Vec3 aims[2] = {{b.center.x, b.center.y, std::min(eye.z, b.height / 2)},
                        {b.center.x, b.center.y, 0.85 * b.height}};
  for (const Vec3& aim : aims) {
    const Vec3 dir = aim - eye;
    const double len = norm(dir);
    if (len < 1e-6) return true;
    double t_hit = std::numeric_limits<double>::infinity();
    for (int i : primitives_[static_cast<std::size_t>(building)]) {
      if (auto t =
              worlds::intersectRay(sim_.primitives()[static_cast<std::size_t>(i)], eye, dir, 1.0)) {
        t_hit = std::min(t_hit, *t);
      }
    }
    if (!std::isfinite(t_hit)) continue;
    // The occupancy map is voxelised: allow a voxel and a half before the exact surface.
    const double slack = 1.5 * sim_.occupancy().config().resolution_m / len;
    const double t_free = sim_.occupancy().castRay(eye, dir, t_hit);
    if (t_free >= t_hit - slack) return true;
  }
  return false;
}

Placement Landmarks::placement(Vec3 eye, double yaw_deg, int building) const {
  const Vec3& a = anchors_[static_cast<std::size_t>(building)];
  const double bearing = worlds::radToDeg(std::atan2(a.y - eye.y, a.x - eye.x));
  const double rel = worlds::wrapDeg(bearing - yaw_deg);
  const double ahead = config_.ahead_half_angle_deg;
  if (std::abs(rel) <= ahead) return Placement::Ahead;
  if (rel > ahead && rel <= 145) return Placement::Left;
  if (rel < -ahead && rel >= -145) return Placement::Right;
  return Placement::Behind;
}

bool Landmarks::uniqueNear(int building, Vec3 at) const {
  const std::string& d = descriptions_[static_cast<std::size_t>(building)];
  for (std::size_t j = 0; j < descriptions_.size(); ++j) {
    if (static_cast<int>(j) == building || descriptions_[j] != d) continue;
    if (distanceTo(static_cast<int>(j), at) <= config_.unique_radius_m) return false;
  }
  return true;
}

double Landmarks::salience(int building) const {
  const auto& b = sim_.world().buildings[static_cast<std::size_t>(building)];
  using worlds::Color;
  double s = 0;
  if (b.isLandmark()) s += 3;
  if (b.color != Color::Grey && b.color != Color::White && b.color != Color::Beige &&
      b.color != Color::Black) {
    s += 1.5;
  }
  const auto hc = worlds::heightClass(b.height);
  if (hc == worlds::HeightClass::Tall) s += 1;
  if (hc == worlds::HeightClass::VeryTall) s += 1.5;
  if (b.shape != worlds::Shape::Box && b.shape != worlds::Shape::House) s += 1;
  if (b.windows != worlds::Windows::None) s += 0.3;
  if (b.shape == worlds::Shape::Tree) s -= 4;
  return s;
}

std::optional<LandmarkMention> Landmarks::forTurn(Vec3 at, double yaw_deg, Vec3 run_start,
                                                  const std::vector<int>& exclude) const {
  const auto& buildings = sim_.world().buildings;
  int best = -1;
  double best_score = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < buildings.size(); ++i) {
    const int bi = static_cast<int>(i);
    if (buildings[i].shape == worlds::Shape::Tree || contains(exclude, bi)) continue;
    if (xyDistance(at, anchors_[i]) > config_.turn_radius_m + 60) continue;  // cheap cut first
    const double d = distanceTo(bi, at);
    if (d > config_.turn_radius_m) continue;
    if (placement(at, yaw_deg, bi) == Placement::Behind) continue;
    const double score = salience(bi) - d / 15;
    if (score <= best_score || !visible(at, bi)) continue;
    best = bi;
    best_score = score;
  }
  if (best < 0) return std::nullopt;
  LandmarkMention m;
  m.building = best;
  m.placement = placement(at, yaw_deg, best);
  m.phrase = descriptions_[static_cast<std::size_t>(best)];
  // A twin of the same description nearby: the pair is the landmark, or the first of them is
  // passed on the way and the turn comes at the second.
  const double c = std::cos(worlds::degToRad(yaw_deg)), s = std::sin(worlds::degToRad(yaw_deg));
  auto along = [&](int b) {
    return (anchors_[static_cast<std::size_t>(b)].x - run_start.x) * c +
           (anchors_[static_cast<std::size_t>(b)].y - run_start.y) * s;
  };
  for (std::size_t j = 0; j < buildings.size(); ++j) {
    const int bj = static_cast<int>(j);
    if (bj == best || descriptions_[j] != m.phrase || contains(exclude, bj)) continue;
    if (xyDistance(anchors_[j], anchors_[static_cast<std::size_t>(best)]) > config_.twin_distance_m)
      continue;
    if (!visible(at, bj) && !visible(run_start, bj)) continue;
    const auto& b = buildings[static_cast<std::size_t>(best)];
    if (along(bj) > 0 && along(bj) < along(best) - 8) {
      m.phrase = "the second of " + pluralPhrase(b, m.phrase, "two");
    } else {
      m.phrase = pluralPhrase(b, m.phrase, "two");
      m.plural = true;
    }
    break;
  }
  return m;
}

std::optional<LandmarkMention> Landmarks::passedOn(Vec3 from, Vec3 to, double yaw_deg,
                                                   const std::vector<int>& exclude) const {
  const Vec3 mid = 0.5 * (from + to);
  const auto& buildings = sim_.world().buildings;
  int best = -1;
  double best_score = 3.5;  // only buildings that stand out are worth a clause of their own
  for (std::size_t i = 0; i < buildings.size(); ++i) {
    const int bi = static_cast<int>(i);
    if (contains(exclude, bi)) continue;
    if (xyDistance(mid, anchors_[i]) > config_.pass_lateral_m + 60) continue;
    const double score = salience(bi);
    if (score <= best_score) continue;
    if (distanceTo(bi, mid) > config_.pass_lateral_m) continue;
    const Placement p = placement(mid, yaw_deg, bi);
    if (p != Placement::Left && p != Placement::Right) continue;
    if (!visible(mid, bi)) continue;
    best = bi;
    best_score = score;
  }
  if (best < 0) return std::nullopt;
  LandmarkMention m;
  m.building = best;
  m.placement = placement(mid, yaw_deg, best);
  m.phrase = descriptions_[static_cast<std::size_t>(best)];
  return m;
}

std::string pluralPhrase(const worlds::Building& b, const std::string& phrase, const char* count) {
  const std::string noun = worlds::shapeNoun(b);
  std::string out = phrase;
  const std::size_t at = out.find(" " + noun);
  if (at != std::string::npos) out.insert(at + 1 + noun.size(), "s");
  if (out.rfind("the ", 0) == 0) out = "the " + std::string(count) + " " + out.substr(4);
  // "with a spire" / "with a glass facade" stay singular in English only per building.
  const std::size_t spire = out.find("with a spire");
  if (spire != std::string::npos) out.replace(spire, 12, "with spires");
  const std::size_t glass = out.find("a glass facade");
  if (glass != std::string::npos) out.replace(glass, 14, "glass facades");
  return out;
}

std::string placementWords(Placement p, int variant) {
  static const char* ahead[] = {"ahead", "ahead of you", "in front of you"};
  static const char* left[] = {"on your left", "on the left", "to your left"};
  static const char* right[] = {"on your right", "on the right", "to your right"};
  const int v = ((variant % 3) + 3) % 3;
  switch (p) {
    case Placement::Ahead: return ahead[v];
    case Placement::Left: return left[v];
    case Placement::Right: return right[v];
    case Placement::Behind: return "behind you";
  }
  return "";
}

}  // namespace fsd::instructions
