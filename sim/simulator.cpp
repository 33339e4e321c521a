#include "sim/simulator.h"

#include <cmath>

#include "core/error.h"

namespace fsd::sim {

using worlds::Vec3;

namespace {
// cos and sin of an angle in degrees, exact at multiples of 90 so that axis-aligned flights
// keep round coordinates (no 1.8e-16 drift in files).
void cosSinDeg(double deg, double& c, double& s) {
  double d = std::fmod(deg, 360.0);
  if (d < 0) d += 360.0;
  if (d == 0)
    c = 1, s = 0;
  else if (d == 90)
    c = 0, s = 1;
  else if (d == 180)
    c = -1, s = 0;
  else if (d == 270)
    c = 0, s = -1;
  else
    c = std::cos(worlds::degToRad(d)), s = std::sin(worlds::degToRad(d));
}

const SimulatorConfig& checked(const SimulatorConfig& c) {
  if (const auto p = findProblem(c)) throwRangeProblem("simulator", *p);
  worlds::Camera{c.camera};  // throws for a camera outside its rules
  return c;
}

// The occupancy budget is checked before the clearance grid and the Bullet world are made:
// nothing is allocated for a world the tree would refuse.
std::vector<worlds::Primitive> budgeted(std::vector<worlds::Primitive> primitives,
                                        const worlds::World& world, const OccupancyConfig& c) {
  checkOccupancy(primitives, c, &world);
  return primitives;
}
}  // namespace

std::optional<RangeProblem> findProblem(const SimulatorConfig& c) {
  if (auto p = findProblem(c.collision)) return p;
  if (auto p = findProblem(c.occupancy)) return p;
  if (auto p = rangeProblem("horizontal_speed", c.horizontal_speed, 0.1, 100, "m/s")) return p;
  if (auto p = rangeProblem("vertical_speed", c.vertical_speed, 0.1, 100, "m/s")) return p;
  return rangeProblem("yaw_rate_deg", c.yaw_rate_deg, 1, 3600, "deg/s");
}

Simulator::Simulator(worlds::World world, Config config)
    : config_(checked(config)),
      world_(std::move(world)),
      clearance_(budgeted(worlds::decompose(world_), world_, config_.occupancy)),
      collision_(world_, clearance_.primitives(), config_.collision),
      occupancy_(clearance_.primitives(), config_.occupancy, &world_) {}

Simulator::~Simulator() = default;

bool Simulator::inBounds(Vec3 p) const {
  const auto& b = world_.bounds;
  return p.x >= b.min.x && p.x <= b.max.x && p.y >= b.min.y && p.y <= b.max.y && p.z >= b.min.z &&
         p.z <= b.max.z;
}

worlds::Pose Simulator::pose() const {
  return {position_, worlds::degToRad(yaw_deg_)};
}

StepRecord Simulator::recordHere(int step, std::optional<Action> action) const {
  StepRecord r;
  r.step = step;
  r.action = action;
  r.position = position_;
  r.yaw_deg = yaw_deg_;
  r.altitude_m = position_.z;
  const double c = clearance_.clearance(position_);
  if (std::isfinite(c)) r.clearance_m = c;
  r.sim_time_s = sim_time_;
  return r;
}

const StepRecord& Simulator::reset(const Episode& episode) {
  return reset(episode.start, episode.goal, episode.max_steps);
}

const StepRecord& Simulator::reset(const FilePose& start, std::optional<Goal> goal, int max_steps) {
  if (max_steps < 1)
    throw Error("simulator: expected a step limit of at least 1, got " + std::to_string(max_steps));
  position_ = start.position;
  yaw_deg_ = worlds::wrapDeg(start.yaw_deg);
  sim_time_ = 0;
  max_steps_ = max_steps;
  goal_ = goal;
  records_.clear();
  StepRecord r = recordHere(0, std::nullopt);
  if (auto c = collision_.overlap(position_)) {
    r.collided = true;
    r.contact = std::move(c);
    r.done = true;
    r.reason = EndReason::Collision;
  } else if (!inBounds(position_)) {
    r.done = true;
    r.reason = EndReason::OutOfBounds;
  }
  records_.push_back(std::move(r));
  return records_.back();
}

PlannedMove planMove(const SimulatorConfig& config, const Vec3& position, double yaw_deg,
                     Action action) {
  const ActionEffect e = actionEffect(action);
  PlannedMove m{position, yaw_deg, 0};
  if (action == Action::Stop) return m;
  if (e.yaw_deg != 0) {
    m.yaw_deg = worlds::wrapDeg(yaw_deg + e.yaw_deg);
    m.duration_s = std::abs(e.yaw_deg) / config.yaw_rate_deg;
    return m;
  }
  double c, s;
  cosSinDeg(yaw_deg, c, s);
  m.position = position + Vec3{e.forward_m * c, e.forward_m * s, e.up_m};
  m.duration_s = std::max(std::abs(e.forward_m) / config.horizontal_speed,
                          std::abs(e.up_m) / config.vertical_speed);
  return m;
}

void Simulator::addHoverTime(double seconds) {
  if (seconds > 0) sim_time_ += seconds;
}

const StepRecord& Simulator::step(Action action) {
  return move(action, nullptr);
}

const StepRecord& Simulator::step(Action action, const MoveDisturbance& disturbance) {
  return move(action, &disturbance);
}

const StepRecord& Simulator::move(Action action, const MoveDisturbance* disturbance) {
  if (records_.empty()) throw Error("simulator: step() before reset()");
  if (done()) {
    throw Error(std::string("simulator: the episode has ended (") +
                toString(records_.back().reason) + ")");
  }
  const int index = static_cast<int>(records_.size());
  std::optional<Contact> contact;
  EndReason reason = EndReason::None;

  const PlannedMove plan = planMove(config_, position_, yaw_deg_, action);
  Vec3 target = plan.position;
  double yaw = plan.yaw_deg;
  if (disturbance && action != Action::Stop) {
    target = target + disturbance->offset_m;
    yaw = worlds::wrapDeg(yaw + disturbance->yaw_deg);
  }
  if (action == Action::Stop) {
    reason = EndReason::Stop;
  } else if (target.x == position_.x && target.y == position_.y && target.z == position_.z) {
    yaw_deg_ = yaw;  // a turn, undisturbed: nothing moves, nothing to sweep
    sim_time_ += plan.duration_s;
  } else {
    const MoveCheck check = collision_.checkMove(position_, target);
    if (check.free) {
      position_ = target;
      yaw_deg_ = yaw;
      sim_time_ += plan.duration_s;
      if (!inBounds(position_)) reason = EndReason::OutOfBounds;
    } else {
      position_ = check.reached;
      sim_time_ += plan.duration_s * check.fraction;
      contact = check.contact;
      reason = EndReason::Collision;
    }
  }
  if (reason == EndReason::None && index >= max_steps_) reason = EndReason::StepLimit;

  StepRecord r = recordHere(index, action);
  r.collided = contact.has_value();
  r.contact = std::move(contact);
  r.done = reason != EndReason::None;
  r.reason = reason;
  if (disturbance && action != Action::Stop) {
    r.faults = StepFaults{disturbance->offset_m, disturbance->yaw_deg, 0};
  }
  records_.push_back(std::move(r));
  return records_.back();
}

}  // namespace fsd::sim
