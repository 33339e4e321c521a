#include <CLI/CLI.hpp>
#include <iostream>
#include <optional>

#include "agent/runtime/fly_session.h"
#include "tools/command.h"
#include "tools/parse_args.h"
#include "worlds/world_json.h"

namespace {

void setupFly(CLI::App& parent) {
  struct Args {
    std::string world, start, out = "fly-output";
    double warn_m = 5;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "fly",
      "Fly a UAV by hand through a world: reads keys and action names from the terminal "
      "or a pipe (type help inside)");
  cmd->add_option("--world", args->world, "world file (fsdvln.world/1)")->required();
  cmd->add_option("--start", args->start,
                  "x,y,z,yaw_deg (default: above the middle of the first street, 20 m up)");
  cmd->add_option("--out", args->out, "folder for snap, depth and map pictures")
      ->capture_default_str();
  cmd->add_option("--warn", args->warn_m,
                  "warn when a move ends closer than this to a building (m)")
      ->capture_default_str();
  cmd->callback([args] {
    fsd::agent::FlyConfig config;
    config.world_file = args->world;
    config.out_dir = args->out;
    config.clearance_warning_m = args->warn_m;
    std::optional<fsd::sim::FilePose> start;
    if (!args->start.empty()) start = fsd::tools::parsePose("--start", args->start);
    fsd::tools::fieldsAsFlags({{"fly: clearance_warning_m", "--warn"}},
                              [&] { fsd::agent::validateFlyConfig(config); });
    auto world = fsd::worlds::loadWorld(args->world);
    config.start = start ? *start : fsd::agent::defaultFlyStart(world);
    fsd::agent::FlySession session(std::move(world), config);
    session.run(std::cin, std::cout, &std::cerr);
  });
}

}  // namespace

FSDVLN_COMMAND("", 40, setupFly);
