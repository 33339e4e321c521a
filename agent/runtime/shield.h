// The safety shield (docs/safety.md): wraps any policy and, before each move, asks the
// simulator whether it keeps its distance (sim::assessMove: the swept check, the exact clearance
// to buildings along the move, a minimum altitude for descents). A hazardous move is replaced by
// the first safe alternative in this order (stop and turns are never replaced: they do not
// move the UAV):
//   forward_9  -> forward_6, forward_3, ascend, turn to the freer side, turn to the other side
//   forward_6  -> forward_3, ascend, turn to the freer side, the other turn
//   forward_3  -> ascend, turn to the freer side, the other turn
//   ascend     -> turn to the freer side, the other turn
//   descend    -> turn to the freer side, the other turn
// The freer side is the one whose new heading has the larger clearance 6 m ahead (0 when the
// sweep there is blocked); left on a tie. Under declared wind a turn drifts and may be unsafe
// too: the order then goes on with the moves not tried yet (ascend, forward_3, forward_6,
// forward_9, descend) and ends with stop, which hits nothing. A safe move is never replaced, so
// oracle playback of references that keep the margin sees no intervention. With declared actuation
// noise and wind the margin of each move grows by the largest displacement that move can get
// (FaultSpec::bound). Each intervention goes into the step record of the executed move
// (StepRecord::intervention: proposed action, reason, least clearance along the refused move).
#pragma once

#include <memory>
#include <optional>

#include "agent/runtime/faults.h"
#include "agent/runtime/policy.h"
#include "sim/move_safety.h"

namespace fsd::sim {
class Simulator;
}

namespace fsd::agent {

struct ShieldConfig {
  sim::SafetyMargins margins;  // 2 m from buildings, descents end at 2 m or higher
  // The declared move faults the margin widens for (only noise and wind count).
  FaultSpec faults;
};

// One decision of the shield, without a policy: `proposed` from the UAV at `at`, the action to
// execute and, when it differs, the intervention.
struct ShieldDecision {
  sim::Action action = sim::Action::Stop;
  std::optional<sim::ShieldIntervention> intervention;
};
ShieldDecision shieldMove(const sim::Simulator& sim, const ShieldConfig& config,
                          const sim::StepRecord& at, sim::Action proposed);

class ShieldedPolicy : public PolicyWrapper {
 public:
  // `sim` must outlive the policy; it is only read (checkMove and clearance).
  ShieldedPolicy(std::unique_ptr<Policy> inner, const sim::Simulator& sim,
                 ShieldConfig config = {});

  void reset(const PolicyContext& context) override;
  std::optional<sim::Action> act(const Observation& observation) override;
  void annotate(sim::StepRecord& record) const override;

  // Interventions since reset().
  long long interventions() const { return interventions_; }
  // Measured wall time spent deciding (the shield's own cost, not the policy's), since reset().
  double shieldSeconds() const { return shield_seconds_; }

 private:
  const sim::Simulator& sim_;
  ShieldConfig config_;
  std::optional<sim::ShieldIntervention> last_;
  long long interventions_ = 0;
  double shield_seconds_ = 0;
};

}  // namespace fsd::agent
