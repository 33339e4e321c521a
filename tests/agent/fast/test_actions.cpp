// Action vectors, the threshold table and normalisation: every primitive survives
// encode -> normalise -> denormalise -> decode, with the default statistics and with fitted
// ones whose percentile clipping would otherwise erase the rare stop.
#include <catch2/catch.hpp>

#include "agent/fast/actions.h"
#include "agent/fast/state.h"
#include "core/error.h"

using namespace fsd::agent::fast;
using fsd::sim::Action;

namespace {

Action roundTrip(Action a, const Normalizer& n) {
  const ActionVector v = encodeAction(a);
  float z[kActionDim];
  n.normalize(v.data(), z);
  ActionVector back;
  n.denormalize(z, back.data());
  return decodeAction(back);
}

// A training split's shape: mostly forward_9 and turns, a stop in about 1 action of 25.
std::vector<std::vector<double>> skewedSamples() {
  std::vector<std::vector<double>> s;
  const std::pair<Action, int> counts[] = {{Action::Forward9, 400},  {Action::Forward6, 60},
                                           {Action::Forward3, 60},   {Action::TurnLeft, 150},
                                           {Action::TurnRight, 150}, {Action::Ascend, 100},
                                           {Action::Descend, 70},    {Action::Stop, 40}};
  for (const auto& [a, n] : counts)
    for (int i = 0; i < n; ++i) {
      const ActionVector v = encodeAction(a);
      s.emplace_back(v.begin(), v.end());
    }
  return s;
}

}  // namespace

TEST_CASE("Each primitive encodes to its vector and decodes back", "[fast][actions]") {
  REQUIRE(encodeAction(Action::Stop) == ActionVector{0, 0, 0, 1});
  REQUIRE(encodeAction(Action::Forward6) == ActionVector{6, 0, 0, 0});
  REQUIRE(encodeAction(Action::TurnRight) == ActionVector{0, -30, 0, 0});
  REQUIRE(encodeAction(Action::Descend) == ActionVector{0, 0, -3, 0});
  for (Action a : fsd::sim::kAllActions) REQUIRE(decodeAction(encodeAction(a)) == a);
}

TEST_CASE("The threshold table", "[fast][actions]") {
  REQUIRE(decodeAction({9, 0, 0, 0.5}) == Action::Stop);
  REQUIRE(decodeAction({9, 0, 0, 0.49}) == Action::Forward9);
  REQUIRE(decodeAction({4.49, 0, 0, 0}) == Action::Forward3);
  REQUIRE(decodeAction({4.5, 0, 0, 0}) == Action::Forward6);
  REQUIRE(decodeAction({7.49, 0, 0, 0}) == Action::Forward6);
  REQUIRE(decodeAction({7.5, 0, 0, 0}) == Action::Forward9);
  // Axes compete in units of their primitive's step: 3 m against 30 deg against 3 m.
  REQUIRE(decodeAction({3, 31, 0, 0}) == Action::TurnLeft);
  REQUIRE(decodeAction({3, -29, 0, 0}) == Action::Forward3);
  REQUIRE(decodeAction({1, -22, 2.1, 0}) == Action::TurnRight);
  REQUIRE(decodeAction({1, -20, 2.1, 0}) == Action::Ascend);
  REQUIRE(decodeAction({1, 10, -2.1, 0}) == Action::Descend);
  REQUIRE(decodeAction({0.1, 1, 0.4, 0}) == Action::Ascend);
  REQUIRE(decodeAction({0.5, 1, 0.2, 0}) == Action::Forward3);
  // No backward primitive: a negative forward does not win the forward axis.
  REQUIRE(decodeAction({-9, 3, 0, 0}) == Action::TurnLeft);
  REQUIRE(decodeAction({0, 0, 0, 0}) == Action::Forward3);
}

TEST_CASE("Every primitive survives normalisation with the default statistics", "[fast][actions]") {
  const Normalization n = defaultNormalization();
  REQUIRE(n.action.mean[0] == Approx(2.25));
  REQUIRE(n.action.std[1] == Approx(15.0));
  REQUIRE(n.action.low == std::vector<double>{0, -30, -3, 0});
  REQUIRE(n.action.high == std::vector<double>{9, 30, 3, 1});
  for (Action a : fsd::sim::kAllActions) REQUIRE(roundTrip(a, n.action) == a);
}

TEST_CASE("Percentile clipping never erases a primitive", "[fast][actions]") {
  const auto samples = skewedSamples();
  // Without the primitives kept, a 1st-95th percentile range drops the stop (4 % of the
  // samples): the test below would fail for it.
  const Normalizer naive = fitNormalizer(samples, 1, 95, {}, actionMinStd());
  REQUIRE(naive.high[3] == 0.0);
  REQUIRE(roundTrip(Action::Stop, naive) != Action::Stop);
  for (double lo : {0.0, 1.0, 5.0})
    for (double hi : {95.0, 99.0, 100.0}) {
      const Normalizer n = fitNormalizer(samples, lo, hi, primitiveVectors(), actionMinStd());
      for (int d = 0; d < kActionDim; ++d)
        REQUIRE(n.std[std::size_t(d)] >= actionMinStd()[std::size_t(d)]);
      for (Action a : fsd::sim::kAllActions) {
        INFO("percentiles " << lo << "-" << hi << ", " << fsd::sim::toString(a));
        REQUIRE(roundTrip(a, n) == a);
      }
    }
  // Clipping acts on values outside the range, in both directions.
  const Normalizer n = fitNormalizer(samples, 1, 99, primitiveVectors(), actionMinStd());
  const double wild[kActionDim] = {40, -200, 9, 3};
  double z[kActionDim], back[kActionDim];
  n.normalize(wild, z);
  n.denormalize(z, back);
  REQUIRE(back[0] == Approx(9));
  REQUIRE(back[1] == Approx(-30));
  REQUIRE(back[2] == Approx(3));
  REQUIRE(back[3] == Approx(1));
}

TEST_CASE("Normalisation statistics as JSON: round trip and errors", "[fast][actions]") {
  Normalization n = defaultNormalization();
  n.action = fitNormalizer(skewedSamples(), 1, 99, primitiveVectors(), actionMinStd());
  n.source = "train split of data/nav30k";
  const std::string text = normalizationJson(n);
  const Normalization back = parseNormalization(text, "m");
  REQUIRE(normalizationJson(back) == text);
  REQUIRE(back.action.mean == n.action.mean);
  REQUIRE(back.state.std == n.state.std);
  REQUIRE(back.source == n.source);

  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const auto at = t.find(from);
    REQUIRE(at != std::string::npos);
    return t.replace(at, from.size(), to);
  };
  REQUIRE_THROWS_WITH(
      parseNormalization(replaced("\"yaw_deg\"", "\"yaw\""), "m"),
      Catch::StartsWith("m: /action/dims: expected [forward_m, yaw_deg, climb_m, stop]"));
  REQUIRE_THROWS_WITH(parseNormalization(replaced("\"std\":[", "\"std\":[0,"), "m"),
                      Catch::StartsWith("m: /action/std: expected an array of 4"));
  REQUIRE_THROWS_AS(parseNormalization("{", "m"), fsd::Error);
  REQUIRE(stateDimNames().size() == std::size_t(kStateDim));
}
