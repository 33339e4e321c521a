#include <CLI/CLI.hpp>
#include <iostream>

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
    const auto world = fsd::worlds::loadWorld(args->file);
    std::cout << (args->json ? fsd::worlds::worldInfoJson(world, args->file)
                             : fsd::worlds::worldInfoText(world, args->file));
  });
}

}  // namespace

FSDVLN_COMMAND("world", 20, setupWorldInfo);
