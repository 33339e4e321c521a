// `fsdvln sim run`: step a UAV through a world from the shell, one step record per line, then
// the summary line (DESIGN.md).
#include <CLI/CLI.hpp>

#include <memory>

#include "sim/script_run.h"
#include "tools/command.h"
#include "tools/parse_args.h"
#include "core/error.h"
#include "worlds/world_json.h"

namespace {

void setupSimRun(CLI::App& parent) {
  struct Args {
    std::string world, start, actions, goal, episode, metrics = "textbook";
    int index = 0;
    double radius = fsd::sim::kDefaultGoalRadius;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "run", "Step a UAV through a world: one step record (JSON) per line, then the summary line");
  cmd->add_option("--world", a->world, "world file (fsdvln.world/1); default: the episode's");
  cmd->add_option("--start", a->start, "start pose x,y,z,yaw_deg; default: the episode's");
  cmd->add_option("--actions", a->actions,
                  "comma-separated actions (stop, forward_3, turn_left, turn_right, ascend, "
                  "descend, forward_6, forward_9); default: the episode's reference actions");
  cmd->add_option("--goal", a->goal, "goal position x,y,z: adds metrics to the summary");
  CLI::Option* radius = cmd->add_option("--radius", a->radius,
                                        "goal radius in metres (default 20, or the episode's)");
  cmd->add_option("--episode", a->episode, "episode file (fsdvln.episode/1 JSON lines)");
  cmd->add_option("--index", a->index, "0-based episode index in --episode (default 0)");
  cmd->add_option("--metrics", a->metrics,
                  "metrics convention: textbook, aerialvln, openfly, citynav, traveluav");
  cmd->callback([a, radius] {
    namespace sim = fsd::sim;
    const sim::MetricConvention convention = sim::parseConvention(a->metrics);
    std::optional<sim::Episode> episode;
    if (!a->episode.empty()) episode = sim::loadEpisode(a->episode, a->index);

    std::string world_path = a->world;
    if (world_path.empty() && episode) world_path = episode->world_path;
    if (world_path.empty()) throw fsd::Error("sim run: expected --world FILE or --episode FILE");

    sim::FilePose start;
    if (!a->start.empty()) {
      start = fsd::tools::parsePose("--start", a->start);
    } else if (episode) {
      start = episode->start;
    } else {
      throw fsd::Error("sim run: expected --start x,y,z,yaw_deg (or --episode FILE)");
    }

    std::vector<sim::Action> actions;
    if (!a->actions.empty()) {
      actions = sim::parseActionList(a->actions);
    } else if (episode && !episode->reference_actions.empty()) {
      actions = episode->reference_actions;
    } else {
      throw fsd::Error("sim run: expected --actions a,b,c (or an episode with reference_actions)");
    }

    std::optional<sim::MetricsInput> metrics;
    if (episode) metrics = sim::metricsInput(*episode);
    if (!a->goal.empty()) {
      const auto g = fsd::tools::parseNumberList("--goal", a->goal, 3, "x,y,z");
      if (!metrics) metrics = sim::MetricsInput{};
      metrics->goal = {{g[0], g[1], g[2]}, a->radius};
    } else if (metrics && radius->count() > 0) {
      metrics->goal.radius_m = a->radius;
    }

    sim::Simulator simulator(fsd::worlds::loadWorld(world_path));
    const int max_steps = episode ? episode->max_steps : sim::kDefaultMaxSteps;
    std::optional<sim::Goal> goal;
    if (metrics) goal = metrics->goal;
    fsd::tools::printLine(sim::stepRecordJson(simulator.reset(start, goal, max_steps)));
    const auto outcome = sim::runScript(simulator, actions, metrics, convention,
                                        [](const sim::StepRecord& r) {
                                          fsd::tools::printLine(sim::stepRecordJson(r));
                                        });
    fsd::tools::printLine(sim::summaryJson(simulator, outcome));
  });
}

}  // namespace

FSDVLN_COMMAND("sim", 10, setupSimRun);
