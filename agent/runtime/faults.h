// Fault injection for safety runs (docs/safety.md): what a real UAV meets that the clean
// simulator does not. Declared in one spec string, seeded per episode, recorded in every step
// record they touch (StepRecord::faults) and in the safety summary:
//   noise:pos=M,yaw=D            actuation noise: each translation ends up to M metres off
//                                (uniform in the ball), each move's heading up to D deg off
//   wind:speed=S,dir=D,gust=G    wind drift: (S m/s towards D deg + a gust uniform in the
//                                G m/s disc, drawn per move) times the move's duration, turns too
//   drop:p=P                     dropped frames: each frame after the first is lost with
//                                probability P and the policy sees the last one it got
//   stall:p=P,steps=N            a stalled slow system: with probability P per step the frames
//                                stop for N steps (the VLSF buffer stays stale), then the next
//                                one gets through
//   depth:sigma=S,dropout=P      depth noise (Gaussian, S metres) and dropouts (a pixel reads 0
//                                with probability P), for policies that take depth
// Items are separated by ';', e.g. "noise:pos=0.2,yaw=2;wind:speed=0.3,dir=90,gust=0.2".
// Frame and depth faults act on what the policy is given, so they apply to policies that take
// frames (depth); the others fly unaffected (the summary says which applied).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "agent/runtime/episode_runner.h"
#include "agent/runtime/policy.h"

namespace fsd::agent {

struct FaultSpec {
  double noise_pos_m = 0, noise_yaw_deg = 0;
  double wind_speed = 0, wind_dir_deg = 0, wind_gust = 0;  // m/s, deg, m/s
  double drop_p = 0;
  double stall_p = 0;
  int stall_steps = 0;
  double depth_sigma_m = 0, depth_dropout = 0;

  bool moves() const { return noise_pos_m > 0 || noise_yaw_deg > 0 || windMax() > 0; }
  bool frames() const { return drop_p > 0 || (stall_p > 0 && stall_steps > 0); }
  bool depth() const { return depth_sigma_m > 0 || depth_dropout > 0; }
  bool any() const { return moves() || frames() || depth(); }
  double windMax() const { return wind_speed + wind_gust; }
  // The largest displacement a move of `duration_s` can get: its noise plus the strongest wind
  // over its duration. The shield widens its margin by it.
  double bound(double duration_s, bool translation) const {
    return (translation ? noise_pos_m : 0) + windMax() * duration_s;
  }
};

// Parses the spec above ("" or "none": no faults); fsd::Error naming the item, the key and what
// was expected (`--faults: 'wind:sped=1': unknown key 'sped' (valid: dir, gust, speed)`).
FaultSpec parseFaultSpec(const std::string& text);
// The canonical spec: every item with a non-zero effect, keys in order; "none" for no faults.
// parseFaultSpec(faultSpecText(s)) == s.
std::string faultSpecText(const FaultSpec& spec);

// Actuation noise and wind for one episode at a time, seeded: the same seed draws the same
// disturbances for the same actions. Every executed action draws the same number of values
// whatever it is, so two runs of one episode stay paired until their actions differ.
class FaultInjector : public MoveDisturber {
 public:
  FaultInjector(const FaultSpec& spec, const sim::SimulatorConfig& sim, std::uint64_t seed);
  ~FaultInjector() override;
  FaultInjector(const FaultInjector&) = delete;
  FaultInjector& operator=(const FaultInjector&) = delete;
  void reset() override;
  sim::MoveDisturbance disturb(const sim::StepRecord& at, sim::Action action) override;

 private:
  struct State;
  FaultSpec spec_;
  sim::SimulatorConfig sim_;
  std::uint64_t seed_;
  std::unique_ptr<State> state_;
};

// Wraps a policy and hands it faulty inputs: dropped and stalled frames (the last frame it got
// instead of the new one), noisy depth. Records the age of the frame behind each action in the
// step record (StepRecord::faults.frame_age_steps).
class FaultyInputsPolicy : public PolicyWrapper {
 public:
  FaultyInputsPolicy(std::unique_ptr<Policy> inner, const FaultSpec& spec, std::uint64_t seed);
  ~FaultyInputsPolicy() override;

  void reset(const PolicyContext& context) override;
  std::optional<sim::Action> act(const Observation& observation) override;
  void annotate(sim::StepRecord& record) const override;

 private:
  struct State;
  FaultSpec spec_;
  std::uint64_t seed_;
  std::unique_ptr<State> state_;
};

}  // namespace fsd::agent
