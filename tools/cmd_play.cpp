#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdint>
#include <iostream>
#include <optional>

#include "agent/runtime/play.h"
#include "core/error.h"
#include "tools/command.h"
#include "tools/dual_flags.h"
#include "tools/parse_args.h"

namespace {

void setupPlay(CLI::App& parent) {
  struct Args {
    std::string scenario, out, metrics = "textbook";
    bool video = false, force = false, quiet = false;
    std::optional<std::uint64_t> seed;
    fsd::tools::DualFlags dual;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "play",
      "Play a scenario (a script, a data set episode or a policy such as fsd) back into a run "
      "dump: frames, depth, trajectory.json, topdown.png, montage.png, metrics.json");
  cmd->add_option("SCENARIO", args->scenario, "scenario file (fsdvln.scenario/1)")->required();
  cmd->add_option("--out", args->out, "the run dump folder (refused if it exists, see --force)")
      ->required();
  cmd->add_flag("--video", args->video, "also write video.mp4");
  cmd->add_option("--metrics", args->metrics,
                  "metrics convention: textbook, aerialvln, openfly, citynav, traveluav")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed,
                  "a policy's sampling seed (default: the scenario's, else 0)");
  cmd->add_flag("--force", args->force, "replace an existing --out folder");
  cmd->add_flag("--quiet", args->quiet, "no progress line");
  fsd::tools::addDualFlags(cmd, args->dual, "none: the synchronous policy runner");
  cmd->callback([args] {
    fsd::agent::PlayOptions options;
    options.dual = fsd::tools::dualConfig(args->dual);
    if (options.dual) options.dual->events = true;
    // Ctrl-C stops the flight between waypoints: threads joined, no dump left behind.
    fsd::tools::InterruptGuard interrupt;
    options.cancel = &fsd::tools::InterruptGuard::flag();
    options.out_dir = args->out;
    options.video = args->video;
    options.force = args->force;
    options.seed = args->seed;
    options.convention = fsd::tools::asFlagError(
        "--metrics", [&] { return fsd::sim::requireConvention(args->metrics); });
    const bool tty = isatty(STDERR_FILENO);
    if (!args->quiet && tty) {
      options.progress = [](const std::string& line) {
        std::cerr << "\rplay: " << line << "\x1b[K" << std::flush;
      };
    }
    const auto scenario = fsd::agent::loadScenario(args->scenario);
    const auto report = fsd::agent::playScenario(scenario, options);
    if (!args->quiet && tty) std::cerr << "\n";
    // The summary names the building hit by its id, from the world file.
    fsd::tools::printLine(fsd::printable("play: " + report.summary));
  });
}

}  // namespace

FSDVLN_COMMAND("", 30, setupPlay);
