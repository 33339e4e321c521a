// `fsdvln world map`: a world seen from above, as PNG (footprints, streets, landmark labels,
// scale bar, north arrow). Episode overlays come with playback (render/top_down_map.h).
#include <CLI/CLI.hpp>

#include "render/image_io.h"
#include "render/top_down_map.h"
#include "tools/command.h"
#include "worlds/world_json.h"

namespace {

void setupWorldMap(CLI::App& parent) {
  struct Args {
    std::string world, out;
    int size = 1024;
    bool no_labels = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "map", "Draw a world from above: footprints in colour, streets, landmarks, scale, north");
  cmd->add_option("--world", args->world, "world file (fsdvln.world/1)")->required();
  cmd->add_option("--out", args->out, "map image, PNG")->required();
  cmd->add_option("--size", args->size, "the longer side in pixels (default 1024)")
      ->check(CLI::Range(64, 16384));
  cmd->add_flag("--no-labels", args->no_labels, "leave out the landmark labels");
  cmd->callback([args] {
    const auto world = fsd::worlds::loadWorld(args->world);
    fsd::render::MapConfig config;
    config.size_px = args->size;
    config.labels = !args->no_labels;
    const fsd::render::TopDownMap map(world, config);
    fsd::render::writePng(args->out, map.draw());
  });
}

}  // namespace

FSDVLN_COMMAND("world", 50, setupWorldMap);
