// `fsdvln sim run`: step a UAV through a world from the shell, one step record per line, then
// the summary line (DESIGN.md).
#include <CLI/CLI.hpp>
#include <climits>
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
                                        "goal radius in metres (default 20, or the episode's)")
                            ->check(fsd::tools::positiveNumber());
  cmd->add_option("--episode", a->episode, "episode file (fsdvln.episode/1 JSON lines)");
  CLI::Option* index =
      cmd->add_option("--index", a->index, "0-based episode index in --episode (default 0)")
          ->check(fsd::tools::integerFrom(0, INT_MAX));
  cmd->add_option("--metrics", a->metrics,
                  "metrics convention: textbook, aerialvln, openfly, citynav, traveluav");
  cmd->callback([a, radius, index] {
    namespace sim = fsd::sim;
    using fsd::tools::FlagError;
    // Every flag is checked before the episode is read, in this order, so that a run with
    // several bad ones always names the same first.
    const sim::MetricConvention convention =
        fsd::tools::asFlagError("--metrics", [&] { return sim::requireConvention(a->metrics); });
    const bool with_episode = !a->episode.empty();
    if (a->world.empty() && !with_episode) {
      throw FlagError("sim run: expected --world FILE or --episode FILE");
    }
    if (index->count() > 0 && !with_episode) {
      throw FlagError("--index: needs --episode FILE, the file it indexes");
    }
    sim::EpisodeOverrides flags;
    if (!a->world.empty()) {
      flags.world = a->world;
      flags.world_path = a->world;
    }
    if (!a->start.empty()) {
      flags.start = fsd::tools::parsePose("--start", a->start);
    } else if (!with_episode) {
      throw FlagError("sim run: expected --start x,y,z,yaw_deg (or --episode FILE)");
    }
    std::optional<std::vector<sim::Action>> actions;
    if (!a->actions.empty()) {
      actions =
          fsd::tools::asFlagError("--actions", [&] { return sim::requireActionList(a->actions); });
    } else if (!with_episode) {
      throw FlagError("sim run: expected --actions a,b,c (or an episode with reference_actions)");
    }
    if (!a->goal.empty()) {
      const auto g = fsd::tools::parseNumberList("--goal", a->goal, 3, "x,y,z");
      flags.goal = sim::Goal{{g[0], g[1], g[2]}, a->radius_m};
    } else if (radius->count() > 0) {
      if (!with_episode) throw FlagError("--radius: needs --goal x,y,z or --episode FILE");
      flags.goal_radius_m = a->radius_m;
    }
    std::optional<sim::Episode> episode;
    if (with_episode) episode = sim::loadEpisode(a->episode, a->index);
    if (!actions && episode->reference_actions.empty()) {
      throw FlagError("sim run: expected --actions a,b,c (or an episode with reference_actions)");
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
