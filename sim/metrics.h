// Episode metrics (DESIGN.md, Metrics) under the five conventions of shared/notes/anchors.md:
// `textbook` (the default), and `aerialvln`, `openfly`, `citynav`, `traveluav`, which reproduce
// how those benchmarks' released code computes NE, success, OSR, SPL and nDTW, so that numbers
// can be put beside theirs. A convention never changes how the episode ran; a collision is never
// a success.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sim/episode.h"
#include "sim/step_record.h"

namespace fsd::sim {

inline constexpr const char* kMetricsSchema = "fsdvln.metrics/1";

enum class MetricConvention { Textbook, AerialVln, OpenFly, CityNav, TravelUav };
const char* toString(MetricConvention c);
// Throws fsd::Error "unknown metrics convention 'X' (valid: textbook, aerialvln, ...)".
MetricConvention requireConvention(const std::string& name);

// What the metrics need besides the step records.
struct MetricsInput {
  Goal goal;
  std::vector<worlds::Vec3> reference_path;  // empty: none
};

struct EpisodeMetrics {
  MetricConvention convention = MetricConvention::Textbook;
  double ne_m = 0;
  bool success = false;
  bool oracle_success = false;
  std::optional<double> spl;   // null where the convention does not compute it
  std::optional<double> ndtw;  // null without a reference path, or not in the convention
  std::optional<double> sdtw;
  double path_length_m = 0;
  int steps = 0;  // executed actions, stop included
  bool collided = false;
  double mission_time_s = 0;
};

struct AggregateMetrics {
  MetricConvention convention = MetricConvention::Textbook;
  int episodes = 0;
  double success_rate = 0, oracle_success_rate = 0, collision_rate = 0;
  double ne_m = 0, path_length_m = 0, steps = 0, mission_time_s = 0;  // means
  std::optional<double> spl, ndtw, sdtw;  // means over the episodes that have them
};

// Path length summed along consecutive points.
double pathLength(const std::vector<worlds::Vec3>& points);
// Euclidean dynamic time warping distance between two point sequences (infinity if one is empty).
double dtwDistance(const std::vector<worlds::Vec3>& a, const std::vector<worlds::Vec3>& b);

EpisodeMetrics computeMetrics(const std::vector<StepRecord>& steps, const MetricsInput& input,
                              MetricConvention convention = MetricConvention::Textbook);
AggregateMetrics aggregate(const std::vector<EpisodeMetrics>& episodes);

// The reference positions of an episode (empty when it has none) and its goal.
MetricsInput metricsInput(const Episode& episode);
// The same for a run's episode; nullopt without a goal (no metrics then).
std::optional<MetricsInput> metricsInput(const ResolvedEpisode& episode);

// `fsdvln.metrics/1` as one compact JSON object; sim/metrics_json.h gives the JSON value.
std::string metricsJson(const EpisodeMetrics& m, bool with_schema = true);
std::string aggregateJson(const AggregateMetrics& m);

}  // namespace fsd::sim
