#include <catch2/catch.hpp>

#include "core/error.h"
#include "sim/metrics.h"
#include "sim/metrics_json.h"

using namespace fsd::sim;
using fsd::worlds::Vec3;

namespace {
// A hand-made flight: 9 + 9 east, 9 + 3 north, stop; 30 m walked, 11 s.
std::vector<StepRecord> flight(EndReason end = EndReason::Stop, bool collided = false) {
  const Vec3 pts[] = {{0, 0, 10}, {9, 0, 10}, {18, 0, 10}, {18, 9, 10}, {18, 12, 10}, {18, 12, 10}};
  std::vector<StepRecord> out;
  for (int i = 0; i < 6; ++i) {
    StepRecord r;
    r.step = i;
    r.position = pts[i];
    r.sim_time_s = 2.0 * i + 1;
    out.push_back(r);
  }
  out.back().done = true;
  out.back().reason = end;
  out.back().collided = collided;
  return out;
}
MetricsInput input() {
  MetricsInput in;
  in.goal.position = {30, 12, 25};  // 19.209 m from the end in 3D, 12 m in xy
  in.reference_path = {{0, 0, 10}, {20, 0, 10}, {20, 25, 10}};  // 45 m
  return in;
}
constexpr double kNe3 = 19.209372712298546;   // sqrt(12^2 + 15^2)
constexpr double kNdtw = 0.4681498075902265;  // exp(-45.538 / (3 x 20)), DTW by hand
}  // namespace

TEST_CASE("textbook metrics of a hand-made flight", "[sim][metrics]") {
  const auto m = computeMetrics(flight(), input(), MetricConvention::Textbook);
  CHECK(m.ne_m == Approx(kNe3));
  CHECK(m.success);
  CHECK(m.oracle_success);
  CHECK(*m.spl == Approx(1.0));  // 45 / max(45, 30)
  CHECK(*m.ndtw == Approx(kNdtw));
  CHECK(*m.sdtw == Approx(kNdtw));
  CHECK(m.path_length_m == Approx(30));
  CHECK(m.steps == 5);
  CHECK(m.mission_time_s == Approx(11));
  CHECK_FALSE(m.collided);

  // Without a reference: L_ref is the straight start-goal distance, no nDTW.
  MetricsInput no_ref = input();
  no_ref.reference_path.clear();
  const auto n = computeMetrics(flight(), no_ref);
  CHECK(*n.spl == Approx(1.0));  // 35.62 / max(35.62, 30)
  CHECK_FALSE(n.ndtw);
  CHECK_FALSE(n.sdtw);
  // A goal whose straight distance is shorter than the walk: SPL below 1.
  no_ref.goal.radius_m = 19.3;
  no_ref.goal.position = {18, 12, 10 + 19.25};
  const auto o = computeMetrics(flight(), no_ref);
  CHECK(o.success);
  CHECK(*o.spl == Approx(std::hypot(std::hypot(18, 12), 19.25) / 30.0).epsilon(1e-9));
}

TEST_CASE("aerialvln: NE and OSR in xy, success at stop or at the step limit, no SPL",
          "[sim][metrics]") {
  const auto m = computeMetrics(flight(), input(), MetricConvention::AerialVln);
  CHECK(m.ne_m == Approx(12));
  CHECK(m.success);
  CHECK(m.oracle_success);
  CHECK_FALSE(m.spl);
  CHECK(*m.ndtw == Approx(kNdtw));
  CHECK(computeMetrics(flight(EndReason::StepLimit), input(), MetricConvention::AerialVln).success);
  CHECK_FALSE(computeMetrics(flight(EndReason::StepLimit), input()).success);  // textbook
  CHECK_FALSE(
      computeMetrics(flight(EndReason::OutOfBounds), input(), MetricConvention::AerialVln).success);
}

TEST_CASE("openfly: 3D, strict radius, SPL straight distance over 1e-3 + walked, unclamped",
          "[sim][metrics]") {
  const auto m = computeMetrics(flight(), input(), MetricConvention::OpenFly);
  CHECK(m.ne_m == Approx(kNe3));
  CHECK(m.success);
  CHECK(*m.spl == Approx(35.62302626111375 / 30.001));
  CHECK(*m.spl > 1);
  CHECK_FALSE(m.ndtw);
  CHECK(computeMetrics(flight(EndReason::StepLimit), input(), MetricConvention::OpenFly).success);
  // Exactly on the radius: textbook counts it (<=), OpenFly does not (<).
  MetricsInput edge = input();
  edge.goal.position = {18, 32, 10};
  CHECK(computeMetrics(flight(), edge, MetricConvention::Textbook).success);
  CHECK_FALSE(computeMetrics(flight(), edge, MetricConvention::OpenFly).success);
}

TEST_CASE("citynav: no stop needed, OSR in xy, no SPL", "[sim][metrics]") {
  const auto m = computeMetrics(flight(EndReason::OutOfBounds), input(), MetricConvention::CityNav);
  CHECK(m.ne_m == Approx(kNe3));
  CHECK(m.success);
  CHECK(m.oracle_success);
  CHECK_FALSE(m.spl);
  CHECK_FALSE(m.ndtw);
  // OSR in xy: a goal high above a waypoint is within reach in 2D only.
  MetricsInput high = input();
  high.goal.position = {9, 0, 60};
  const auto h = computeMetrics(flight(), high, MetricConvention::CityNav);
  CHECK(h.oracle_success);
  CHECK_FALSE(computeMetrics(flight(), high, MetricConvention::OpenFly).oracle_success);
}

TEST_CASE("traveluav: NE to the last reference point, SPL on L_ref - 20", "[sim][metrics]") {
  const auto m = computeMetrics(flight(), input(), MetricConvention::TravelUav);
  CHECK(m.ne_m == Approx(13.152946437965905));  // to (20, 25, 10)
  CHECK(m.success);
  CHECK(*m.spl == Approx(25.0 / 30.0));  // L = 45 - 20, max(L / max(L, 30), 0)
  CHECK_FALSE(
      computeMetrics(flight(EndReason::StepLimit), input(), MetricConvention::TravelUav).success);
}

TEST_CASE("a collision is never a success, in any convention", "[sim][metrics]") {
  for (const char* name : {"textbook", "aerialvln", "openfly", "citynav", "traveluav"}) {
    const auto m =
        computeMetrics(flight(EndReason::Collision, true), input(), requireConvention(name));
    CHECK_FALSE(m.success);
    CHECK(m.collided);
    if (m.spl) CHECK(*m.spl == 0);
    if (m.sdtw) CHECK(*m.sdtw == 0);
  }
  CHECK_THROWS_WITH(requireConvention("vlnce"), Catch::Contains("valid: textbook, aerialvln"));
}

TEST_CASE("aggregates are means, metrics.json has DESIGN.md's fields", "[sim][metrics]") {
  const auto ok = computeMetrics(flight(), input());
  const auto bad = computeMetrics(flight(EndReason::Collision, true), input());
  const auto a = aggregate({ok, bad});
  CHECK(a.episodes == 2);
  CHECK(a.success_rate == Approx(0.5));
  CHECK(a.collision_rate == Approx(0.5));
  CHECK(*a.spl == Approx(0.5));
  const std::string j = metricsJson(ok);
  for (const char* f : {"\"schema\":\"fsdvln.metrics/1\"", "\"convention\":\"textbook\"",
                        "\"ne_m\":", "\"success\":true", "\"oracle_success\":", "\"spl\":",
                        "\"ndtw\":", "\"sdtw\":", "\"path_length_m\":30.0", "\"steps\":5",
                        "\"collided\":false", "\"mission_time_s\":11.0"}) {
    CHECK(j.find(f) != std::string::npos);
  }
  CHECK(aggregateJson(a).find("\"collision_rate\": 0.5") != std::string::npos);
}

TEST_CASE("a run's metrics input: its goal and reference positions, none without a goal",
          "[sim][metrics]") {
  ResolvedEpisode run;
  run.episode.goal = Goal{{30, 12, 25}, 15};
  run.episode.reference_path = {{{0, 0, 10}, 0}, {{20, 0, 10}, 0}};
  CHECK_FALSE(metricsInput(run));
  run.has_goal = true;
  const auto in = metricsInput(run);
  REQUIRE(in);
  CHECK(in->goal.radius_m == 15);
  REQUIRE(in->reference_path.size() == 2);
  CHECK(in->reference_path[1].x == 20);
}

TEST_CASE("the metrics value and the metrics line are the same object", "[sim][metrics]") {
  const auto m = computeMetrics(flight(), input(), MetricConvention::AerialVln);
  CHECK(metricsToJson(m).dump() == metricsJson(m));
  CHECK(metricsToJson(m, false).dump() == metricsJson(m, false));
  CHECK_FALSE(metricsToJson(m, false).contains("schema"));
  CHECK(metricsToJson(m)["spl"].is_null());
}

TEST_CASE("metrics read back as the file states them, and a bad field is named", "[sim][metrics]") {
  for (MetricConvention c : {MetricConvention::Textbook, MetricConvention::OpenFly}) {
    const auto m = computeMetrics(flight(EndReason::Collision, true), input(), c);
    const fsd::json::Json j = metricsToJson(m);
    const EpisodeMetrics back = metricsFromJson("e.jsonl:3", j, "/metrics");
    // Read back and written again: the same bytes, so a resumed evaluation writes what an
    // uninterrupted one does.
    CHECK(metricsToJson(back).dump() == j.dump());
    CHECK(back.convention == c);
    CHECK(back.collided);
    CHECK(back.spl.has_value() == m.spl.has_value());
  }
  fsd::json::Json j = metricsToJson(computeMetrics(flight(), input()));
  j["success"] = 1;
  CHECK_THROWS_WITH(metricsFromJson("e.jsonl:3", j, "/metrics"),
                    "e.jsonl:3: /metrics/success: expected true or false, got 1");
  j = metricsToJson(computeMetrics(flight(), input()));
  j["convention"] = "vln";
  CHECK_THROWS_WITH(metricsFromJson("e.jsonl:3", j, "/metrics"),
                    "e.jsonl:3: /metrics/convention: expected a metrics convention, got \"vln\"");
  CHECK(aggregateToJson(aggregate({computeMetrics(flight(), input())}))["episodes"] == 1);
}
