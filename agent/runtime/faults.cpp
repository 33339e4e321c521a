#include "agent/runtime/faults.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <vector>

#include "core/error.h"
#include "core/random.h"
#include "core/text.h"
#include "sim/occupancy.h"

namespace fsd::agent {

namespace {

struct Key {
  const char* name;
  double* value;
  double lo, hi;
  const char* unit;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto at = s.find(sep, start);
    out.push_back(s.substr(start, at == std::string::npos ? std::string::npos : at - start));
    if (at == std::string::npos) break;
    start = at + 1;
  }
  return out;
}

// The shortest decimal text that reads back as the same double (90, 0.25, 0.0000001); the
// exponent form only for what has no short decimal one.
std::string shortNumber(double v) {
  for (int decimals = 0; decimals <= 17; ++decimals) {
    const std::string s = fsd::format("%.*f", decimals, v);
    if (std::strtod(s.c_str(), nullptr) == v) return s;
  }
  for (int digits = 1; digits <= 17; ++digits) {
    const std::string s = fsd::format("%.*g", digits, v);
    if (std::strtod(s.c_str(), nullptr) == v) return s;
  }
  return fsd::format("%.17g", v);
}

}  // namespace

FaultSpec parseFaultSpec(const std::string& text) {
  FaultSpec spec;
  const std::string all = trim(text);
  if (all.empty() || all == "none") return spec;
  double stallSteps = 0;
  bool seen[5] = {false, false, false, false, false};
  for (const std::string& raw : split(all, ';')) {
    const std::string item = trim(raw);
    if (item.empty()) continue;
    const std::string where = "--faults: '" + item + "'";
    const auto colon = item.find(':');
    const std::string name = trim(item.substr(0, colon));
    std::vector<Key> keys;
    keys.reserve(3);
    int slot = -1;
    if (name == "noise") {
      slot = 0;
      keys.assign(
          {{"pos", &spec.noise_pos_m, 0, 5, "m"}, {"yaw", &spec.noise_yaw_deg, 0, 45, "deg"}});
    } else if (name == "wind") {
      slot = 1;
      keys.assign({{"dir", &spec.wind_dir_deg, -360, 360, "deg"},
                   {"gust", &spec.wind_gust, 0, 20, "m/s"},
                   {"speed", &spec.wind_speed, 0, 20, "m/s"}});
    } else if (name == "drop") {
      slot = 2;
      keys.assign({{"p", &spec.drop_p, 0, 1, ""}});
    } else if (name == "stall") {
      slot = 3;
      keys.assign({{"p", &spec.stall_p, 0, 1, ""}, {"steps", &stallSteps, 1, 1000, "steps"}});
    } else if (name == "depth") {
      slot = 4;
      keys.assign(
          {{"dropout", &spec.depth_dropout, 0, 1, ""}, {"sigma", &spec.depth_sigma_m, 0, 10, "m"}});
    } else {
      throw Error(where + ": unknown fault '" + name +
                  "' (valid: depth, drop, noise, stall, wind)");
    }
    if (seen[slot]) throw Error(where + ": fault '" + name + "' given twice");
    seen[slot] = true;
    if (colon == std::string::npos || trim(item.substr(colon + 1)).empty()) {
      throw Error(where + ": expected " + name + ":KEY=VALUE[,KEY=VALUE], got no keys");
    }
    std::vector<std::string> given;
    for (const std::string& pairRaw : split(item.substr(colon + 1), ',')) {
      const std::string pair = trim(pairRaw);
      const auto eq = pair.find('=');
      const std::string key = trim(pair.substr(0, eq));
      Key* k = nullptr;
      for (Key& candidate : keys)
        if (key == candidate.name) k = &candidate;
      if (!k) {
        std::string valid;
        for (const Key& candidate : keys)
          valid += (valid.empty() ? "" : ", ") + std::string(candidate.name);
        throw Error(where + ": unknown key '" + key + "' (valid: " + valid + ")");
      }
      if (std::find(given.begin(), given.end(), key) != given.end())
        throw Error(where + ": " + key + " given twice");
      given.push_back(key);
      const std::string value = eq == std::string::npos ? "" : trim(pair.substr(eq + 1));
      char* end = nullptr;
      const double v = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || !std::isfinite(v)) {
        throw Error(where + ": " + key + ": expected a number, got '" + value + "'");
      }
      if (v < k->lo || v > k->hi) {
        throw Error(where + ": " + key + ": expected " + shortNumber(k->lo) + " to " +
                    shortNumber(k->hi) + (*k->unit ? std::string(" ") + k->unit : "") + ", got " +
                    value);
      }
      *k->value = v;
    }
    if (slot == 3) {
      if (stallSteps != std::floor(stallSteps) || stallSteps < 1) {
        throw Error(where + ": steps: expected a whole number of at least 1, got " +
                    shortNumber(stallSteps));
      }
      spec.stall_steps = static_cast<int>(stallSteps);
    }
  }
  return spec;
}

std::string faultSpecText(const FaultSpec& s) {
  std::vector<std::string> items;
  auto item = [&](const char* name, std::vector<std::pair<const char*, double>> keys) {
    std::string t = std::string(name) + ":";
    for (std::size_t i = 0; i < keys.size(); ++i)
      t += (i ? "," : "") + std::string(keys[i].first) + "=" + shortNumber(keys[i].second);
    items.push_back(t);
  };
  if (s.noise_pos_m > 0 || s.noise_yaw_deg > 0)
    item("noise", {{"pos", s.noise_pos_m}, {"yaw", s.noise_yaw_deg}});
  if (s.windMax() > 0)
    item("wind", {{"speed", s.wind_speed}, {"dir", s.wind_dir_deg}, {"gust", s.wind_gust}});
  if (s.drop_p > 0) item("drop", {{"p", s.drop_p}});
  if (s.stall_p > 0 && s.stall_steps > 0)
    item("stall", {{"p", s.stall_p}, {"steps", double(s.stall_steps)}});
  if (s.depth()) item("depth", {{"sigma", s.depth_sigma_m}, {"dropout", s.depth_dropout}});
  if (items.empty()) return "none";
  std::string out;
  for (const std::string& t : items) out += (out.empty() ? "" : ";") + t;
  return out;
}

// ---- moves

struct FaultInjector::State {
  explicit State(std::uint64_t seed) : rng(seed) {}
  Rng rng;
};

FaultInjector::FaultInjector(const FaultSpec& spec, const sim::SimulatorConfig& sim,
                             std::uint64_t seed)
    : spec_(spec), sim_(sim), seed_(seed), state_(std::make_unique<State>(seed)) {}

FaultInjector::~FaultInjector() = default;

void FaultInjector::reset() {
  state_ = std::make_unique<State>(seed_);
}

sim::MoveDisturbance FaultInjector::disturb(const sim::StepRecord& at, sim::Action action) {
  Rng& rng = state_->rng;
  // Always six draws: a point in the unit ball (rejection would draw a varying number), a yaw,
  // a point in the unit disc.
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  const double uy = rng.uniform(), g1 = rng.uniform(), g2 = rng.uniform();
  sim::MoveDisturbance d;
  if (action == sim::Action::Stop) return d;
  const sim::PlannedMove plan = sim::planMove(sim_, at.position, at.yaw_deg, action);
  const bool translation = !(plan.position.x == at.position.x && plan.position.y == at.position.y &&
                             plan.position.z == at.position.z);
  if (translation && spec_.noise_pos_m > 0) {
    // Uniform in the ball: radius by the cube root, direction uniform on the sphere.
    const double r = spec_.noise_pos_m * std::cbrt(u1);
    const double z = 2 * u2 - 1, phi = 2 * M_PI * u3, rho = std::sqrt(1 - z * z);
    d.offset_m = {r * rho * std::cos(phi), r * rho * std::sin(phi), r * z};
  }
  d.yaw_deg = spec_.noise_yaw_deg * (2 * uy - 1);
  if (spec_.windMax() > 0) {
    const double dir = worlds::degToRad(spec_.wind_dir_deg);
    const double gr = spec_.wind_gust * std::sqrt(g1), ga = 2 * M_PI * g2;
    const double vx = spec_.wind_speed * std::cos(dir) + gr * std::cos(ga);
    const double vy = spec_.wind_speed * std::sin(dir) + gr * std::sin(ga);
    d.offset_m = d.offset_m + worlds::Vec3{vx * plan.duration_s, vy * plan.duration_s, 0};
  }
  return d;
}

// ---- inputs

struct FaultyInputsPolicy::State {
  explicit State(std::uint64_t seed) : rng(seed) {}
  Rng rng;
  cv::Mat held;             // the last frame the policy got
  int held_step = -1;       // its step
  int stall_left = 0;       // steps of the current stall still to come
  bool recovering = false;  // a stall just ended: the next frame gets through
  int age = 0;              // of the frame behind the last action
  sim::DepthImage depth;
};

FaultyInputsPolicy::FaultyInputsPolicy(std::unique_ptr<Policy> inner, const FaultSpec& spec,
                                       std::uint64_t seed)
    : PolicyWrapper(std::move(inner)),
      spec_(spec),
      seed_(seed),
      state_(std::make_unique<State>(seed)) {}

FaultyInputsPolicy::~FaultyInputsPolicy() = default;

void FaultyInputsPolicy::reset(const PolicyContext& context) {
  state_ = std::make_unique<State>(seed_);
  PolicyWrapper::reset(context);
}

std::optional<sim::Action> FaultyInputsPolicy::act(const Observation& observation) {
  State& s = *state_;
  Observation o = observation;
  const int step = observation.record ? observation.record->step : 0;
  // Two draws per step whatever happens, so that the stream does not depend on the frames.
  const double drop = s.rng.uniform(), stall = s.rng.uniform();
  s.age = 0;
  if (observation.rgb) {
    bool fresh = true;
    if (s.held_step >= 0) {
      if (s.stall_left > 0) {
        --s.stall_left;
        fresh = false;
        s.recovering = s.stall_left == 0;
      } else if (s.recovering) {
        s.recovering = false;  // the slow system is back: this frame is its first
      } else if (spec_.stall_steps > 0 && stall < spec_.stall_p) {
        s.stall_left = spec_.stall_steps - 1;
        s.recovering = s.stall_left == 0;
        fresh = false;
      } else if (drop < spec_.drop_p) {
        fresh = false;
      }
    }
    if (fresh) {
      observation.rgb->copyTo(s.held);
      s.held_step = step;
    } else {
      o.rgb = &s.held;
      s.age = step - s.held_step;
    }
  }
  if (observation.depth && spec_.depth()) {
    s.depth = *observation.depth;
    for (float& d : s.depth.depth) {
      const double u = s.rng.uniform();
      const double n = s.rng.normalPaired();
      if (u < spec_.depth_dropout) {
        d = 0;
      } else {
        d = static_cast<float>(std::max(0.0, double(d) + spec_.depth_sigma_m * n));
      }
    }
    o.depth = &s.depth;
  }
  return PolicyWrapper::act(o);
}

void FaultyInputsPolicy::annotate(sim::StepRecord& record) const {
  if (!record.faults) record.faults.emplace();
  record.faults->frame_age_steps = state_->age;
  PolicyWrapper::annotate(record);
}

}  // namespace fsd::agent
