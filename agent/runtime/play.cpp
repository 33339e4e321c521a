#include "agent/runtime/play.h"

#include <filesystem>

#include "agent/model/fsd_model.h"
#include "agent/runtime/environment.h"
#include "agent/runtime/episode_runner.h"
#include "agent/runtime/policy.h"
#include "agent/runtime/run_recorder.h"
#include "core/error.h"
#include "core/text.h"
#include "worlds/describe.h"
#include "worlds/generator.h"
#include "worlds/world_json.h"

namespace fsd::agent {

namespace fs = std::filesystem;

namespace {
std::string policyName(const Scenario& scenario) {
  if (scenario.script) return "script";
  if (scenario.policy) return *scenario.policy;
  return "oracle";
}
}  // namespace

PlayReport playScenario(const Scenario& scenario, const PlayOptions& options) {
  const sim::ResolvedEpisode episode = resolveEpisode(scenario);
  worlds::World world = scenario.generate ? worlds::generateWorld(*scenario.generate)
                                          : worlds::loadWorld(episode.episode.world_path);

  const std::string name = policyName(scenario);
  PolicyOptions po;
  po.script = scenario.script;
  // The oracle is the one policy handed the reference (its job is to replay it); any other
  // policy flying an episode gets only the context the runner gives it.
  if (name == "oracle") {
    po.reference_actions = episode.episode.reference_actions;
    po.episode_id = episode.episode.episode_id;
  }
  po.model_path = scenario.model_path;
  if (scenario.episode) {
    const std::string vocab =
        (fs::path(scenario.episode->file_path).parent_path() / "vocab.json").string();
    if (fs::exists(vocab)) po.dataset_vocab_path = vocab;
  }
  po.seed = options.seed.value_or(scenario.seed.value_or(0));
  if (options.dual) {
    if (name != "fsd")
      throw Error("--mode " + std::string(toString(options.dual->mode)) +
                  ": the dual-system runtime flies policy fsd (a slow and a fast system); this "
                  "scenario's policy is '" +
                  name + "'");
    if (!po.model_path.empty())
      po.model = std::make_shared<const model::FsdModel>(model::FsdModel::load(po.model_path));
  }
  // Also for the dual-system runtime: the model's checks (a model, its vocabulary).
  const std::unique_ptr<Policy> policy = makePolicy(name, po);

  RecorderConfig rc;
  rc.dump = scenario.dump;
  rc.dump.video = scenario.dump.video || options.video;
  rc.convention = options.convention;
  rc.force = options.force;
  rc.depth_max_range_m = scenario.camera.max_range;
  RunRecorder recorder(options.out_dir, rc);

  EnvironmentConfig ec;
  ec.camera = scenario.camera;
  Environment env(std::move(world), ec);

  const int max_steps = episode.episode.max_steps;
  const auto onStep = [&](const StepView& v) {
    if (options.cancel && options.cancel->load()) throw Error("interrupted");
    recorder.onStep(v);
    if (!options.progress) return;
    const sim::StepRecord& r = v.record;
    options.progress("step " + std::to_string(r.step) + "/" + std::to_string(max_steps) + " " +
                     (r.action ? sim::toString(*r.action) : "start") + " (" + fixed(r.position.x) +
                     ", " + fixed(r.position.y) + ", " + fixed(r.position.z) + ")" +
                     (r.done ? std::string(" ") + sim::toString(r.reason) : ""));
  };
  RunResult result;
  if (options.dual) {
    DualSystemConfig dc = *options.dual;
    dc.seed = po.seed;
    dc.cancel = options.cancel;
    result = runDualSystem(env, po.model, episode, dc, recorder.needs(), onStep);
  } else {
    result = runEpisode(env, *policy, episode, recorder.needs(), onStep);
  }

  RunDump dump = recorder.finish(result, episode, env.world());
  PlayReport report;
  report.files = std::move(dump.files);
  report.metrics = dump.metrics;
  report.steps = static_cast<int>(result.steps.size()) - 1;
  report.reason = result.reason;
  report.script_ended = result.policy_silent;
  report.contact = result.steps.back().contact;
  std::string how;
  if (result.policy_silent) {
    how = "the script ended without stop";
  } else if (result.reason == sim::EndReason::Collision && report.contact) {
    const worlds::Building* b = env.world().find(report.contact->building);
    how = "collision with " +
          (b ? b->id + " (" + worlds::describe(*b) + ")" : std::string("the ground"));
  } else {
    how = std::string("ended by ") + sim::toString(result.reason);
  }
  report.summary = std::to_string(report.steps) + " steps, " + how + "; dump in " + options.out_dir;
  if (report.metrics) {
    report.summary += " (NE " + fixed(report.metrics->ne_m) + " m, " +
                      (report.metrics->success ? "success" : "no success") + ")";
  }
  return report;
}

}  // namespace fsd::agent
