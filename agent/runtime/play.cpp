#include "agent/runtime/play.h"

#include <cstdio>

#include "agent/runtime/environment.h"
#include "agent/runtime/episode_runner.h"
#include "agent/runtime/policy.h"
#include "agent/runtime/run_recorder.h"
#include "worlds/describe.h"
#include "core/error.h"
#include "worlds/generator.h"
#include "core/text.h"
#include "worlds/world_json.h"

namespace fsd::agent {
PlayReport playScenario(const Scenario& scenario, const PlayOptions& options) {
  std::optional<sim::Episode> episode;
  if (scenario.episode) episode = sim::loadEpisode(scenario.episode->file_path, scenario.episode->index);

  worlds::World world;
  std::string worldLabel;
  if (scenario.world) {
    world = worlds::loadWorld(scenario.world_path);
    worldLabel = *scenario.world;
  } else if (scenario.generate) {
    worlds::GeneratorConfig g;
    g.style = scenario.generate->style;
    g.seed = scenario.generate->seed;
    g.size_m = scenario.generate->size_m;
    world = worlds::generateWorld(g);
    worldLabel = "generated:" + std::string(worlds::toString(g.style)) + ":" + std::to_string(g.seed);
  } else {
    world = worlds::loadWorld(episode->world_path);
    worldLabel = episode->world;
  }

  EpisodeSpec spec;
  spec.start = scenario.start ? *scenario.start : episode->start;
  if (scenario.goal) {
    spec.goal = scenario.goal;
  } else if (episode) {
    spec.goal = episode->goal;
  }
  spec.instruction = scenario.instruction ? *scenario.instruction
                                          : (episode ? episode->instruction : std::string());
  spec.max_steps = scenario.max_steps ? *scenario.max_steps
                                      : (episode ? episode->max_steps : sim::kDefaultMaxSteps);
  spec.episode_id = episode ? episode->episode_id : std::string();
  spec.episode = episode ? &*episode : nullptr;

  std::unique_ptr<Policy> policy;
  if (scenario.script) {
    policy = std::make_unique<ScriptPolicy>(*scenario.script);
  } else if (scenario.episode) {
    policy = std::make_unique<OraclePolicy>();
  } else {
    throw Error("policy '" + *scenario.policy +
                "' is not available: this build plays scripts and data set episodes only");
  }

  RecorderConfig rc;
  rc.frames = scenario.dump.frames;
  rc.depth = scenario.dump.depth;
  rc.video = scenario.dump.video || options.video;
  rc.metrics = options.metrics;
  rc.force = options.force;
  rc.depth_max_range = scenario.camera.max_range;
  RunRecorder recorder(options.out_dir, rc);

  EnvironmentConfig ec;
  ec.camera = scenario.camera;
  Environment env(std::move(world), ec);

  const RunResult result = runEpisode(env, *policy, spec, recorder.needs(), [&](const StepView& v) {
    recorder.onStep(v);
    if (options.progress) {
      const sim::StepRecord& r = v.record;
      options.progress("step " + std::to_string(r.step) + "/" + std::to_string(spec.max_steps) +
                       " " + (r.action ? sim::actionName(*r.action) : "start") + " (" +
                       fixed(r.position.x) + ", " + fixed(r.position.y) + ", " + fixed(r.position.z) +
                       ")" + (r.done ? std::string(" ") + sim::endReasonName(r.reason) : ""));
    }
  });

  RunInfo info;
  info.episode_id = spec.episode_id;
  info.world = worldLabel;
  info.instruction = spec.instruction;
  info.goal = spec.goal;
  if (episode) {
    for (const sim::FilePose& p : episode->reference_path) info.reference_path.push_back(p.position);
    info.clauses = episode->clauses;
  }

  PlayReport report;
  report.files = recorder.finish(result, info, env.world());
  report.steps = static_cast<int>(result.steps.size()) - 1;
  report.reason = result.reason;
  report.script_ended = result.policy_silent;
  report.contact = result.steps.back().contact;
  if (spec.goal) {
    sim::MetricsInput mi;
    mi.goal = *spec.goal;
    mi.reference_path = info.reference_path;
    report.metrics = sim::computeMetrics(result.steps, mi, options.metrics);
  }
  std::string how;
  if (result.policy_silent) {
    how = "the script ended without stop";
  } else if (result.reason == sim::EndReason::Collision && report.contact) {
    const worlds::Building* b = env.world().find(report.contact->building);
    how = "collision with " + (b ? b->id + " (" + worlds::describe(*b) + ")" : std::string("the ground"));
  } else {
    how = std::string("ended by ") + sim::endReasonName(result.reason);
  }
  report.summary = std::to_string(report.steps) + " steps, " + how + "; dump in " + options.out_dir;
  if (report.metrics) {
    report.summary += " (NE " + fixed(report.metrics->ne_m) + " m, " +
                      (report.metrics->success ? "success" : "no success") + ")";
  }
  return report;
}

}  // namespace fsd::agent
