// `fsdvln world map`: a world seen from above, as PNG (footprints, streets, landmark labels,
// scale bar, north arrow); with --episode, the episode's reference path, start and goal.
#include <CLI/CLI.hpp>
#include <climits>

#include "agent/runtime/run_pictures.h"
#include "render/image_io.h"
#include "render/top_down_map.h"
#include "sim/episode.h"
#include "tools/command.h"
#include "tools/outputs.h"
#include "tools/parse_args.h"
#include "worlds/world_json.h"

namespace {

void setupWorldMap(CLI::App& parent) {
  struct Args {
    std::string world, out, episode;
    fsd::render::MapConfig map;
    int index = 0;
    bool no_labels = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "map", "Draw a world from above: footprints in colour, streets, landmarks, scale, north");
  cmd->add_option("--world", args->world, "world file (fsdvln.world/1)")->required();
  cmd->add_option("--out", args->out, "map image, PNG")->required();
  cmd->add_option("--size", args->map.size_px,
                  "the longer side in pixels (default " + std::to_string(args->map.size_px) + ")")
      ->check(CLI::Range(64, 16384));
  cmd->add_flag("--no-labels", args->no_labels, "leave out the landmark labels");
  cmd->add_option("--episode", args->episode,
                  "episode file (fsdvln.episode/1): draw its reference path, start and goal");
  // NONNEGATIVE is what --help showed with CLI::NonNegativeNumber, whose message quoted 1.8e308.
  CLI::Option* index =
      cmd->add_option("--index", args->index, "0-based episode index in --episode (default 0)")
          ->check(fsd::tools::integerFrom(0, INT_MAX, "NONNEGATIVE"));
  cmd->callback([args, index] {
    if (args->episode.empty() && index->count() > 0) {
      throw fsd::tools::FlagError("--index: needs --episode FILE, the file it indexes");
    }
    if (!args->episode.empty() && args->no_labels) {
      // An episode map is drawn with its landmarks' labels, which say what the instruction names.
      throw fsd::tools::FlagError(
          "--no-labels: not with --episode (an episode map keeps its labels)");
    }
    fsd::tools::checkOutputFile(args->out);
    const auto world = fsd::worlds::loadWorld(args->world);
    if (!args->episode.empty()) {
      const auto episode = fsd::sim::loadEpisode(args->episode, args->index);
      fsd::render::writePng(args->out,
                            fsd::agent::drawEpisodeMap(world, episode, args->map.size_px));
      return;
    }
    fsd::render::MapConfig config = args->map;
    config.labels = !args->no_labels;
    const fsd::render::TopDownMap map(world, config);
    fsd::render::writePng(args->out, map.draw());
  });
}

}  // namespace

FSDVLN_COMMAND("world", 50, setupWorldMap);
