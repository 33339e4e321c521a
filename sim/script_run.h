// Playing a fixed list of actions through the simulator, as `fsdvln sim run` does: every step
// record as it happens, actions after the end counted as ignored, and the summary line of
// DESIGN.md.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "sim/metrics.h"
#include "sim/simulator.h"

namespace fsd::sim {

struct ScriptOutcome {
  int ignored = 0;                        // actions given after the episode ended
  std::optional<EpisodeMetrics> metrics;  // with a goal
};

// Steps `sim` (already reset) through `actions`, calling `on_step` for each new record.
ScriptOutcome runScript(Simulator& sim, const std::vector<Action>& actions,
                        const std::optional<MetricsInput>& metrics_input,
                        MetricConvention convention,
                        const std::function<void(const StepRecord&)>& on_step = {});

// {"summary": {"steps", "reason", "ignored", "sim_time_s", "metrics"}} on one line.
std::string summaryJson(const Simulator& sim, const ScriptOutcome& outcome);

}  // namespace fsd::sim
