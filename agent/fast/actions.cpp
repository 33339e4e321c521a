#include "agent/fast/actions.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "agent/fast/normalization_json.h"
#include "agent/fast/state.h"
#include "core/json_reader.h"

namespace fsd::agent::fast {

const std::array<const char*, kActionDim>& actionDimNames() {
  static const std::array<const char*, kActionDim> names = {"forward_m", "yaw_deg", "climb_m",
                                                            "stop"};
  return names;
}

ActionVector encodeAction(sim::Action a) {
  const sim::ActionEffect e = sim::actionEffect(a);
  return {e.forward_m, e.yaw_deg, e.up_m, a == sim::Action::Stop ? 1.0 : 0.0};
}

sim::Action decodeAction(const ActionVector& v) {
  if (v[3] >= kStopThreshold) return sim::Action::Stop;
  const double f = std::max(v[0], 0.0) / kForwardUnit_m, y = std::abs(v[1]) / kYawUnit_deg;
  const double c = std::abs(v[2]) / kClimbUnit_m;
  if (f >= y && f >= c) {
    if (v[0] < kForward6Threshold) return sim::Action::Forward3;
    return v[0] < kForward9Threshold ? sim::Action::Forward6 : sim::Action::Forward9;
  }
  if (y >= c) return v[1] > 0 ? sim::Action::TurnLeft : sim::Action::TurnRight;
  return v[2] > 0 ? sim::Action::Ascend : sim::Action::Descend;
}

template <typename T>
void Normalizer::normalize(const double* x, T* z) const {
  for (int d = 0; d < dims(); ++d) {
    const auto i = std::size_t(d);
    z[d] = T((std::clamp(x[d], low[i], high[i]) - mean[i]) / std[i]);
  }
}

template <typename T>
void Normalizer::denormalize(const T* z, double* x) const {
  for (int d = 0; d < dims(); ++d) {
    const auto i = std::size_t(d);
    x[d] = std::clamp(double(z[d]) * std[i] + mean[i], low[i], high[i]);
  }
}

template void Normalizer::normalize<float>(const double*, float*) const;
template void Normalizer::normalize<double>(const double*, double*) const;
template void Normalizer::denormalize<float>(const float*, double*) const;
template void Normalizer::denormalize<double>(const double*, double*) const;

namespace {
// numpy's default percentile: linear interpolation between the order statistics.
double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double r = p / 100.0 * double(v.size() - 1);
  const auto lo = std::size_t(std::floor(r)), hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (r - double(lo)) * (v[hi] - v[lo]);
}
}  // namespace

Normalizer fitNormalizer(const std::vector<std::vector<double>>& samples, double lowPercentile,
                         double highPercentile, const std::vector<std::vector<double>>& keep,
                         const std::vector<double>& minStd) {
  if (samples.empty()) throw std::invalid_argument("fitNormalizer: no samples");
  if (!(0 <= lowPercentile && lowPercentile <= highPercentile && highPercentile <= 100))
    throw std::invalid_argument("fitNormalizer: percentiles must satisfy 0 <= low <= high <= 100");
  const std::size_t D = minStd.size();
  Normalizer n;
  for (std::size_t d = 0; d < D; ++d) {
    std::vector<double> column;
    for (const auto& s : samples) {
      if (s.size() != D) throw std::invalid_argument("fitNormalizer: samples of unequal sizes");
      column.push_back(s[d]);
    }
    double lo = percentile(column, lowPercentile), hi = percentile(column, highPercentile);
    for (const auto& k : keep) {
      lo = std::min(lo, k.at(d));
      hi = std::max(hi, k.at(d));
    }
    double sum = 0, sq = 0;
    for (double& x : column) {
      x = std::clamp(x, lo, hi);
      sum += x;
    }
    const double mean = sum / double(column.size());
    for (double x : column) sq += (x - mean) * (x - mean);
    n.mean.push_back(mean);
    n.std.push_back(std::max(std::sqrt(sq / double(column.size())), minStd[d]));
    n.low.push_back(lo);
    n.high.push_back(hi);
  }
  return n;
}

const std::vector<double>& actionMinStd() {
  static const std::vector<double> s = {0.5, 5.0, 0.5, 0.05};
  return s;
}

std::vector<std::vector<double>> primitiveVectors() {
  std::vector<std::vector<double>> out;
  for (sim::Action a : sim::kAllActions) {
    const ActionVector v = encodeAction(a);
    out.emplace_back(v.begin(), v.end());
  }
  return out;
}

Normalization defaultNormalization() {
  Normalization n;
  const auto prims = primitiveVectors();
  n.action = fitNormalizer(prims, n.low_percentile, n.high_percentile, prims, actionMinStd());
  // forward, left, up, sin, cos, altitude, turns, since_turn, steps: the data set's paths run
  // 50-150 m at 10-40 m altitude with about 23 actions and 3 clauses.
  n.state.mean = {50, 0, 0, 0, 0, 25, 2, 20, 12};
  n.state.std = {40, 40, 10, 1, 1, 10, 2, 20, 8};
  n.state.low = {-200, -200, -100, -1, -1, 0, 0, 0, 0};
  n.state.high = {200, 200, 100, 1, 1, 200, 50, 500, 200};
  return n;
}

// ---------------------------------------------------------------- JSON

namespace {

json::Json normalizerJson(const Normalizer& n, const char* const* names) {
  json::Json o = json::Json::object();
  json::Json dims = json::Json::array();
  for (int d = 0; d < n.dims(); ++d) dims.push_back(names[d]);
  o["dims"] = dims;
  o["mean"] = n.mean;
  o["std"] = n.std;
  o["low"] = n.low;
  o["high"] = n.high;
  return o;
}

Normalizer readNormalizer(const std::string& label, const json::Json& v, const std::string& ptr,
                          const char* const* names, int D) {
  json::ObjectReader r(label, v, ptr);
  const auto dims = r.strings("dims");
  for (int d = 0; d < D; ++d)
    if (int(dims.size()) != D || dims[std::size_t(d)] != names[d]) {
      std::string expected;
      for (int i = 0; i < D; ++i) expected += std::string(i ? ", " : "") + names[i];
      r.failAt("dims", "[" + expected + "]");
    }
  Normalizer n;
  n.mean = r.numbers("mean", std::size_t(D));
  n.std = r.numbers("std", std::size_t(D));
  n.low = r.numbers("low", std::size_t(D));
  n.high = r.numbers("high", std::size_t(D));
  for (int d = 0; d < D; ++d) {
    const auto i = std::size_t(d);
    if (!(n.std[i] > 0))
      json::failValue(label, json::childPointer(r.pointerOf("std"), i), "a positive number",
                      v["std"][i]);
    if (!(n.low[i] <= n.high[i]))
      json::failValue(label, json::childPointer(r.pointerOf("high"), i),
                      "a number at least low[" + std::to_string(d) + "]", v["high"][i]);
  }
  r.finish();
  return n;
}

}  // namespace

json::Json normalizationToJson(const Normalization& n) {
  json::Json o = json::Json::object();
  o["action"] = normalizerJson(n.action, actionDimNames().data());
  o["state"] = normalizerJson(n.state, stateDimNames().data());
  o["low_percentile"] = n.low_percentile;
  o["high_percentile"] = n.high_percentile;
  o["source"] = n.source;
  json::putExtras(o, n.extras);
  return o;
}

std::string normalizationJson(const Normalization& n) {
  return normalizationToJson(n).dump();
}

Normalization parseNormalization(const std::string& text, const std::string& label) {
  const json::Json doc = json::parse(text, label);
  json::ObjectReader r(label, doc, "");
  Normalization n;
  n.action = readNormalizer(label, r.require("action", "an object"), "/action",
                            actionDimNames().data(), kActionDim);
  n.state = readNormalizer(label, r.require("state", "an object"), "/state", stateDimNames().data(),
                           kStateDim);
  n.low_percentile = r.number("low_percentile");
  n.high_percentile = r.number("high_percentile");
  if (!(0 <= n.low_percentile && n.low_percentile <= n.high_percentile && n.high_percentile <= 100))
    r.failAt("high_percentile", "a percentile from low_percentile to 100");
  n.source = r.string("source");
  n.extras = r.finish();
  return n;
}

}  // namespace fsd::agent::fast
