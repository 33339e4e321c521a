#include "sim/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace fsd::sim {

using worlds::Vec3;

namespace {
constexpr MetricConvention kConventions[] = {
    MetricConvention::Textbook, MetricConvention::AerialVln, MetricConvention::OpenFly,
    MetricConvention::CityNav, MetricConvention::TravelUav};

double dist3(Vec3 a, Vec3 b) {
  return norm(a - b);
}
double dist2(Vec3 a, Vec3 b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

// Where success, OSR and NE differ between conventions (shared/notes/anchors.md).
struct Rules {
  bool planar_ne = false;              // NE in xy (AerialVLN)
  bool planar_osr = false;             // OSR in xy (AerialVLN, CityNav)
  bool strict = false;                 // distance < radius instead of <= (OpenFly, CityNav)
  bool success_at_step_limit = false;  // the end of the step budget counts like stop
  bool success_any_end = false;        // no stop needed (CityNav)
  bool ndtw = false;
};

Rules rulesOf(MetricConvention c) {
  Rules r;
  switch (c) {
    case MetricConvention::Textbook: r.ndtw = true; break;
    case MetricConvention::AerialVln:
      r.planar_ne = r.planar_osr = true;
      r.success_at_step_limit = true;
      r.ndtw = true;
      break;
    case MetricConvention::OpenFly:
      r.strict = true;
      r.success_at_step_limit = true;
      break;
    case MetricConvention::CityNav:
      r.strict = true;
      r.planar_osr = true;
      r.success_any_end = true;
      break;
    case MetricConvention::TravelUav: break;
  }
  return r;
}
}  // namespace

const char* toString(MetricConvention c) {
  switch (c) {
    case MetricConvention::Textbook: return "textbook";
    case MetricConvention::AerialVln: return "aerialvln";
    case MetricConvention::OpenFly: return "openfly";
    case MetricConvention::CityNav: return "citynav";
    case MetricConvention::TravelUav: return "traveluav";
  }
  return "textbook";
}

MetricConvention requireConvention(const std::string& name) {
  std::string valid;
  for (MetricConvention c : kConventions) {
    if (name == toString(c)) return c;
    valid += std::string(valid.empty() ? "" : ", ") + toString(c);
  }
  throw Error("unknown metrics convention '" + name + "' (valid: " + valid + ")");
}

double pathLength(const std::vector<Vec3>& points) {
  double sum = 0;
  for (std::size_t i = 1; i < points.size(); ++i) sum += dist3(points[i - 1], points[i]);
  return sum;
}

double dtwDistance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (a.empty() || b.empty()) return kInf;
  const std::size_t m = b.size();
  std::vector<double> prev(m + 1, kInf), cur(m + 1, kInf);
  prev[0] = 0;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = kInf;
    for (std::size_t j = 1; j <= m; ++j) {
      const double best = std::min({prev[j], cur[j - 1], prev[j - 1]});
      cur[j] = dist3(a[i - 1], b[j - 1]) + best;
    }
    std::swap(prev, cur);
  }
  return prev[m];
}

MetricsInput metricsInput(const Episode& e) {
  MetricsInput in;
  in.goal = e.goal;
  for (const FilePose& p : e.reference_path) in.reference_path.push_back(p.position);
  return in;
}

std::optional<MetricsInput> metricsInput(const ResolvedEpisode& e) {
  if (!e.has_goal) return std::nullopt;
  return metricsInput(e.episode);
}

EpisodeMetrics computeMetrics(const std::vector<StepRecord>& steps, const MetricsInput& input,
                              MetricConvention convention) {
  EpisodeMetrics m;
  m.convention = convention;
  if (steps.empty()) return m;
  const Rules rules = rulesOf(convention);
  const Vec3 goal = input.goal.position;
  const double radius = input.goal.radius_m;
  const auto& ref = input.reference_path;

  std::vector<Vec3> waypoints;
  for (const StepRecord& s : steps) {
    waypoints.push_back(s.position);
    m.collided = m.collided || s.collided;
  }
  const StepRecord& last = steps.back();
  const Vec3 start = waypoints.front(), end = waypoints.back();
  m.steps = last.step;
  m.mission_time_s = last.sim_time_s;
  m.path_length_m = pathLength(waypoints);

  auto within = [&](double d) { return rules.strict ? d < radius : d <= radius; };
  auto goalDistance = [&](Vec3 p) { return rules.planar_ne ? dist2(p, goal) : dist3(p, goal); };

  // TravelUAV measures NE to the last reference point; everyone else to the goal.
  const Vec3 ne_target =
      convention == MetricConvention::TravelUav && !ref.empty() ? ref.back() : goal;
  m.ne_m = rules.planar_ne ? dist2(end, ne_target) : dist3(end, ne_target);

  const bool ended_ok = last.reason == EndReason::Stop || rules.success_any_end ||
                        (rules.success_at_step_limit && last.reason == EndReason::StepLimit);
  m.success = !m.collided && ended_ok && within(goalDistance(end));

  for (Vec3 p : waypoints) {
    const double d = rules.planar_osr ? dist2(p, goal) : dist3(p, goal);
    if (within(d)) m.oracle_success = true;
  }

  const double walked = m.path_length_m;
  const double l_ref = ref.size() >= 2 ? pathLength(ref) : dist3(start, goal);
  switch (convention) {
    case MetricConvention::Textbook: {
      const double denom = std::max(l_ref, walked);
      m.spl = m.success ? (denom > 0 ? l_ref / denom : 1.0) : 0.0;
      break;
    }
    case MetricConvention::OpenFly:
      // Their walked length starts at 1e-3 and the ratio is not clamped.
      m.spl = m.success ? dist3(start, goal) / (1e-3 + walked) : 0.0;
      break;
    case MetricConvention::TravelUav: {
      const double l = l_ref - radius;
      const double denom = std::max(l, walked);
      m.spl = m.success && denom > 0 ? std::max(l / denom, 0.0) : 0.0;
      break;
    }
    case MetricConvention::AerialVln:
    case MetricConvention::CityNav: break;  // not computed by their code
  }

  if (rules.ndtw && !ref.empty()) {
    m.ndtw = std::exp(-dtwDistance(waypoints, ref) / (static_cast<double>(ref.size()) * radius));
    m.sdtw = m.success ? *m.ndtw : 0.0;
  }
  return m;
}

AggregateMetrics aggregate(const std::vector<EpisodeMetrics>& episodes) {
  AggregateMetrics a;
  if (episodes.empty()) return a;
  a.convention = episodes.front().convention;
  a.episodes = static_cast<int>(episodes.size());
  double spl = 0, ndtw = 0, sdtw = 0;
  int n_spl = 0, n_ndtw = 0, n_sdtw = 0;
  for (const EpisodeMetrics& e : episodes) {
    a.success_rate += e.success;
    a.oracle_success_rate += e.oracle_success;
    a.collision_rate += e.collided;
    a.ne_m += e.ne_m;
    a.path_length_m += e.path_length_m;
    a.steps += e.steps;
    a.mission_time_s += e.mission_time_s;
    if (e.spl) spl += *e.spl, ++n_spl;
    if (e.ndtw) ndtw += *e.ndtw, ++n_ndtw;
    if (e.sdtw) sdtw += *e.sdtw, ++n_sdtw;
  }
  const double n = a.episodes;
  a.success_rate /= n;
  a.oracle_success_rate /= n;
  a.collision_rate /= n;
  a.ne_m /= n;
  a.path_length_m /= n;
  a.steps /= n;
  a.mission_time_s /= n;
  if (n_spl) a.spl = spl / n_spl;
  if (n_ndtw) a.ndtw = ndtw / n_ndtw;
  if (n_sdtw) a.sdtw = sdtw / n_sdtw;
  return a;
}

}  // namespace fsd::sim
