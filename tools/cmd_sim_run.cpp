// `fsdvln sim run`: step a UAV through a world from the shell, one step record per line, then
// the summary line (DESIGN.md).
#include <CLI/CLI.hpp>
#include <memory>

#include "core/error.h"
#include "sim/script_run.h"
#include "tools/command.h"
#include "tools/parse_args.h"
#include "worlds/world_json.h"

namespace {

void setupSimRun(CLI::App& parent) {
  struct Args {
    std::string world, start, actions, goal, episode, metrics = "textbook";
    int index = 0;
    double radius_m = fsd::sim::kDefaultGoalRadius;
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
  CLI::Option* radius = cmd->add_option("--radius", a->radius_m,
                                        "goal radius in metres (default 20, or the episode's)");
  cmd->add_option("--episode", a->episode, "episode file (fsdvln.episode/1 JSON lines)");
  cmd->add_option("--index", a->index, "0-based episode index in --episode (default 0)");
  cmd->add_option("--metrics", a->metrics,
                  "metrics convention: textbook, aerialvln, openfly, citynav, traveluav");
  cmd->callback([a, radius] {
    namespace sim = fsd::sim;
    const sim::MetricConvention convention = sim::requireConvention(a->metrics);
    std::optional<sim::Episode> episode;
    if (!a->episode.empty()) episode = sim::loadEpisode(a->episode, a->index);
    // Flags are checked in this order so that a run with several bad ones names the same first.
    if (a->world.empty() && !episode) {
      throw fsd::Error("sim run: expected --world FILE or --episode FILE");
    }
    sim::EpisodeOverrides flags;
    if (!a->world.empty()) {
      flags.world = a->world;
      flags.world_path = a->world;
    }
    if (!a->start.empty()) {
      flags.start = fsd::tools::parsePose("--start", a->start);
    } else if (!episode) {
      throw fsd::Error("sim run: expected --start x,y,z,yaw_deg (or --episode FILE)");
    }
    std::optional<std::vector<sim::Action>> actions;
    if (!a->actions.empty()) {
      actions = sim::requireActionList(a->actions);
    } else if (!episode || episode->reference_actions.empty()) {
      throw fsd::Error("sim run: expected --actions a,b,c (or an episode with reference_actions)");
    }
    if (!a->goal.empty()) {
      const auto g = fsd::tools::parseNumberList("--goal", a->goal, 3, "x,y,z");
      flags.goal = sim::Goal{{g[0], g[1], g[2]}, a->radius_m};
    } else if (radius->count() > 0) {
      flags.goal_radius_m = a->radius_m;
    }
    const sim::ResolvedEpisode run = sim::resolveEpisode(std::move(episode), flags);

    sim::Simulator simulator(fsd::worlds::loadWorld(run.episode.world_path));
    const sim::FilePose& start = run.episode.start;
    fsd::tools::printLine(
        sim::stepRecordJson(simulator.reset(start, run.goal(), run.episode.max_steps)));
    const auto outcome = sim::runScript(
        simulator, actions ? *actions : run.episode.reference_actions, sim::metricsInput(run),
        convention,
        [](const sim::StepRecord& r) { fsd::tools::printLine(sim::stepRecordJson(r)); });
    fsd::tools::printLine(sim::summaryJson(simulator, outcome));
  });
}

}  // namespace

FSDVLN_COMMAND("sim", 10, setupSimRun);
