// `fsdvln world octomap`: the occupancy tree of a world, written for octovis.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>

#include "core/text.h"
#include "sim/occupancy.h"
#include "tools/command.h"
#include "tools/outputs.h"
#include "tools/parse_args.h"
#include "worlds/geometry.h"
#include "worlds/world_json.h"

namespace {

void setupWorldOctomap(CLI::App& parent) {
  struct Args {
    std::string world, out;
    fsd::sim::OccupancyMap::Config occupancy;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "octomap", "Build the OctoMap occupancy tree of a world and write it (.bt, for octovis)");
  cmd->add_option("--world", a->world, "world file (fsdvln.world/1)")->required();
  cmd->add_option("--out", a->out, "output file, OctoMap binary (.bt)")->required();
  cmd->add_option("--resolution", a->occupancy.resolution_m,
                  fsd::format("voxel size in metres (default %g)", a->occupancy.resolution_m))
      ->check(fsd::tools::positiveNumber("POSITIVE"));  // the help text of CLI::PositiveNumber
  cmd->callback([a] {
    fsd::tools::checkOutputFile(a->out);
    const auto world = fsd::worlds::loadWorld(a->world);
    const fsd::sim::OccupancyMap map = fsd::tools::fieldsAsFlags(
        {{"octree resolution", "--resolution"}, {"octree: resolution_m", "--resolution"}}, [&] {
          return fsd::sim::OccupancyMap(fsd::worlds::decompose(world), a->occupancy, &world);
        });
    map.writeBinary(a->out);
    char line[256];
    std::snprintf(line, sizeof line, "%s: %zu occupied voxels at %g m, %.1f MB in memory",
                  fsd::printable(a->out).c_str(), map.occupiedLeaves(), a->occupancy.resolution_m,
                  static_cast<double>(map.memoryBytes()) / 1e6);
    fsd::tools::printLine(line);
  });
}

}  // namespace

FSDVLN_COMMAND("world", 60, setupWorldOctomap);
