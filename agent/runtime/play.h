// `fsdvln play`: a scenario played back into a run dump — script playback, oracle playback of a
// data set episode, or a registered policy.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "agent/runtime/dual_system.h"
#include "agent/runtime/scenario.h"
#include "sim/metrics.h"
#include "sim/step_record.h"

namespace fsd::agent {

struct PlayOptions {
  std::string out_dir;
  bool video = false;  // on top of the scenario's dump.video
  sim::MetricConvention convention = sim::MetricConvention::Textbook;
  bool force = false;
  std::optional<std::uint64_t> seed;  // the policy's seed, over the scenario's `seed`
  // Fly an fsd policy with the dual-system runtime in this mode (its seed and sample steps are
  // the scenario's); none: the synchronous policy runner. Any other policy refuses a mode.
  std::optional<DualSystemConfig> dual;
  // Checked between waypoints: when it turns true the run stops (threads joined) and nothing is
  // left in out_dir; playScenario throws fsd::Error "interrupted".
  const std::atomic<bool>* cancel = nullptr;
  // Called once per waypoint with a one-line progress text.
  std::function<void(const std::string&)> progress;
};

struct PlayReport {
  int steps = 0;  // executed actions, stop included
  sim::EndReason reason = sim::EndReason::None;
  bool script_ended = false;  // the policy fell silent before the episode ended
  std::optional<sim::Contact> contact;
  std::optional<sim::EpisodeMetrics> metrics;  // those the dump's metrics.json holds
  std::vector<std::string> files;
  // One line for people: how the run ended and where the dump is.
  std::string summary;
};

// Resolves the scenario's episode, makes its policy by name ("script" for a `script`, its
// `policy`, or "oracle" for an `episode` alone), runs it and records the dump. A policy flying
// a data set episode is checked against the data set's vocabulary (vocab.json beside the
// episode file, when there is one). Throws fsd::Error on bad input, an unknown policy or a bad
// model included; nothing is left in out_dir then.
PlayReport playScenario(const Scenario& scenario, const PlayOptions& options);

}  // namespace fsd::agent
