#include <CLI/CLI.hpp>
#include <iostream>

#include "core/error.h"
#include "tools/command.h"
#include "worlds/world_info.h"
#include "worlds/world_json.h"

namespace {

void setupWorldInfo(CLI::App& parent) {
  struct Args {
    std::string file;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "info", "Validate a world file and summarise it: counts per shape, bounds, landmarks");
  cmd->add_option("FILE", args->file, "world file (fsdvln.world/1)")->required();
  cmd->add_flag("--json", args->json, "print fsdvln.world_info/1 JSON instead of text");
  cmd->callback([args] {
    auto world = fsd::worlds::loadWorld(args->file);
    if (args->json) {
      std::cout << fsd::worlds::worldInfoJson(world, args->file);
      return;
    }
    // The summary puts the world's name and the landmarks' ids into its lines as they are: a
    // newline in one would start a line of its own, which printing line by line cannot undo.
    world.name = fsd::printable(world.name, 200);
    for (auto& b : world.buildings) b.id = fsd::printable(b.id, 200);
    fsd::tools::printText(fsd::worlds::worldInfoText(world, args->file));
  });
}

}  // namespace

FSDVLN_COMMAND("world", 20, setupWorldInfo);
