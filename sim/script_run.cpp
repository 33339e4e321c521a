#include "sim/script_run.h"

#include "sim/metrics_json.h"

namespace fsd::sim {

ScriptOutcome runScript(Simulator& sim, const std::vector<Action>& actions,
                        const std::optional<MetricsInput>& metrics_input,
                        MetricConvention convention,
                        const std::function<void(const StepRecord&)>& on_step) {
  ScriptOutcome out;
  for (Action a : actions) {
    if (sim.done()) {
      ++out.ignored;
      continue;
    }
    const StepRecord& r = sim.step(a);
    if (on_step) on_step(r);
  }
  if (metrics_input) out.metrics = computeMetrics(sim.records(), *metrics_input, convention);
  return out;
}

std::string summaryJson(const Simulator& sim, const ScriptOutcome& outcome) {
  using json::Json;
  const StepRecord& last = sim.last();
  Json s;
  s["steps"] = last.step;
  const char* reason = toString(last.reason);
  s["reason"] = reason ? Json(reason) : Json(nullptr);
  s["ignored"] = outcome.ignored;
  s["sim_time_s"] = roundForFile(sim.simTime());
  s["metrics"] = outcome.metrics ? metricsToJson(*outcome.metrics) : Json(nullptr);
  Json j;
  j["summary"] = s;
  return j.dump();
}

}  // namespace fsd::sim
