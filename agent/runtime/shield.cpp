#include "agent/runtime/shield.h"

#include <algorithm>
#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include "sim/simulator.h"

namespace fsd::agent {

namespace {

using sim::Action;

bool translates(Action a) {
  return a == Action::Forward3 || a == Action::Forward6 || a == Action::Forward9 ||
         a == Action::Ascend || a == Action::Descend;
}

// Small enough to be nothing a sensor tells apart, large enough for the rounding of positions.
constexpr double kSlack = 1e-3;

// One candidate's verdict: its hazard (None: safe) and the least clearance along it.
struct Verdict {
  sim::Hazard hazard = sim::Hazard::None;
  double min_clearance_m = 0;
};

Verdict judge(const sim::Simulator& sim, const ShieldConfig& config, const sim::StepRecord& at,
              Action a) {
  Verdict v;
  if (a == Action::Stop) return v;
  const FaultSpec& faults = config.faults;
  const double radius = sim.config().collision.uav_radius;
  const sim::PlannedMove plan = sim::planMove(sim.config(), at.position, at.yaw_deg, a);
  const sim::ClearanceIndex& index = sim.clearanceIndex();
  // What a turn can drift (wind only): the reserve every move must leave for the next turn.
  const double turnDrift = faults.bound(
      sim::planMove(sim.config(), at.position, at.yaw_deg, Action::TurnLeft).duration_s, false);
  if (!translates(a)) {
    v.min_clearance_m = index.clearance(at.position);
    if (turnDrift > 0 && v.min_clearance_m - turnDrift < radius + kSlack)
      v.hazard = sim::Hazard::Drift;
    return v;
  }
  const double bound = faults.bound(plan.duration_s, true);
  sim::SafetyMargins m = config.margins;
  m.building_m += bound;
  const sim::MoveAssessment assessed = sim::assessMove(sim, at.position, plan.position, m);
  v.hazard = assessed.hazard;
  v.min_clearance_m = assessed.min_clearance_m;
  if (v.hazard != sim::Hazard::None || !faults.moves()) return v;
  // Disturbed: the flight strays from the segment by up to bound * t at fraction t; it must stay
  // clear of every building by the radius all along, of the ground by the radius, and end with
  // room for a turn's drift.
  const double robust = index.segmentClearance(
      at.position, plan.position, radius + bound + turnDrift + 1, nullptr, nullptr, bound);
  const double endClear = index.clearance(plan.position) - bound;
  // The noise grows along the move (t x offset): none at the start, all of it at the end.
  const double lowest = std::min(at.position.z, plan.position.z - faults.noise_pos_m);
  if (robust < radius + kSlack || endClear < radius + turnDrift + kSlack ||
      lowest < radius + kSlack) {
    v.hazard = sim::Hazard::Drift;
  }
  return v;
}

// Clearance 6 m ahead along the heading a turn gives, 0 when the way there is blocked.
double freedom(const sim::Simulator& sim, const sim::StepRecord& at, Action turn) {
  const sim::PlannedMove turned = sim::planMove(sim.config(), at.position, at.yaw_deg, turn);
  const sim::PlannedMove ahead =
      sim::planMove(sim.config(), at.position, turned.yaw_deg, Action::Forward6);
  if (!sim.checkMove(at.position, ahead.position).free) return 0;
  return sim.clearance(ahead.position);
}

}  // namespace

ShieldDecision shieldMove(const sim::Simulator& sim, const ShieldConfig& config,
                          const sim::StepRecord& at, Action proposed) {
  ShieldDecision d;
  d.action = proposed;
  if (proposed == Action::Stop) return d;
  // Undisturbed, a turn never moves the UAV: nothing to check.
  if (!translates(proposed) && config.faults.windMax() <= 0) return d;
  const Verdict first = judge(sim, config, at, proposed);
  if (first.hazard == sim::Hazard::None) return d;

  std::vector<Action> order;
  switch (proposed) {
    case Action::Forward9: order = {Action::Forward6, Action::Forward3, Action::Ascend}; break;
    case Action::Forward6: order = {Action::Forward3, Action::Ascend}; break;
    case Action::Forward3: order = {Action::Ascend}; break;
    default: break;
  }
  // The turns, the freer side first; which side that is costs two sweeps, so it is decided only
  // when the shorter moves have all failed.
  const std::size_t turns = translates(proposed) ? order.size() : std::string::npos;
  if (translates(proposed)) {
    order.push_back(Action::TurnLeft);
    order.push_back(Action::TurnRight);
  }
  // Only with wind can a turn be unsafe (its drift): then a move away, the least first, and in
  // the end a stop, which ends the episode but hits nothing.
  for (Action a : {Action::Ascend, Action::Forward3, Action::Forward6, Action::Forward9,
                   Action::Descend, Action::Stop}) {
    if (std::find(order.begin(), order.end(), a) == order.end() && a != proposed)
      order.push_back(a);
  }
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (i == turns && freedom(sim, at, Action::TurnRight) > freedom(sim, at, Action::TurnLeft))
      std::swap(order[i], order[i + 1]);
    if (judge(sim, config, at, order[i]).hazard == sim::Hazard::None) {
      d.action = order[i];
      break;
    }
  }
  // The least clearance along the refused move, exactly (it is at most the start's: only what is
  // within that can be nearer), capped at 100 m for the file.
  const sim::PlannedMove plan = sim::planMove(sim.config(), at.position, at.yaw_deg, proposed);
  const double reach = std::min(100.0, sim.clearance(at.position)) + 1e-9;
  const double least =
      std::min(100.0, sim.clearanceIndex().segmentClearance(at.position, plan.position, reach));
  d.intervention =
      sim::ShieldIntervention{proposed, sim::toString(first.hazard), std::max(0.0, least)};
  return d;
}

ShieldedPolicy::ShieldedPolicy(std::unique_ptr<Policy> inner, const sim::Simulator& sim,
                               ShieldConfig config)
    : PolicyWrapper(std::move(inner)), sim_(sim), config_(config) {}

void ShieldedPolicy::reset(const PolicyContext& context) {
  last_.reset();
  interventions_ = 0;
  shield_seconds_ = 0;
  PolicyWrapper::reset(context);
}

std::optional<sim::Action> ShieldedPolicy::act(const Observation& observation) {
  last_.reset();
  const std::optional<sim::Action> proposed = PolicyWrapper::act(observation);
  if (!proposed || !observation.record) return proposed;
  const auto t0 = std::chrono::steady_clock::now();
  ShieldDecision d = shieldMove(sim_, config_, *observation.record, *proposed);
  shield_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (d.intervention) {
    last_ = std::move(d.intervention);
    ++interventions_;
  }
  return d.action;
}

void ShieldedPolicy::annotate(sim::StepRecord& record) const {
  if (last_) record.intervention = last_;
  PolicyWrapper::annotate(record);
}

}  // namespace fsd::agent
