#include <CLI/CLI.hpp>
#include <cstdio>

#include "core/error.h"
#include "tools/command.h"
#include "tools/outputs.h"
#include "tools/parse_args.h"
#include "worlds/generator.h"
#include "worlds/world_json.h"

namespace {

void setupWorldGenerate(CLI::App& parent) {
  struct Args {
    std::string style, out;
    fsd::worlds::GeneratorConfig config;  // --style is parsed into it
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "generate", "Generate a city of one style from a seed (the same seed gives the same file)");
  cmd->add_option("--style", args->style, "downtown, industrial, park, village or harbor")
      ->required();
  cmd->add_option("--seed", args->config.seed, "random seed (a non-negative integer)")->required();
  cmd->add_option("--size", args->config.size_m, "side of the square city in metres, 100 to 3000")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "world file to write (fsdvln.world/1)")->required();
  cmd->callback([args] {
    const auto style = fsd::worlds::parseStyle(args->style);
    if (!style) {
      throw fsd::tools::FlagError("--style: expected one of " + fsd::worlds::styleWords() +
                                  ", got \"" + fsd::printable(args->style, 200) + "\"");
    }
    fsd::worlds::GeneratorConfig config = args->config;
    config.style = *style;
    fsd::tools::fieldsAsFlags({{"generator: size", "--size"}},
                              [&] { fsd::worlds::validateGeneratorConfig(config); });
    fsd::tools::checkOutputFile(args->out);
    const fsd::worlds::World world = fsd::worlds::generateWorld(config);
    fsd::worlds::saveWorld(world, args->out);
    std::size_t landmarks = 0;
    for (const auto& b : world.buildings) landmarks += b.isLandmark() ? 1 : 0;
    char line[512];
    std::snprintf(line, sizeof line,
                  "%s: %s, seed %llu, %g x %g m: %zu buildings (%zu landmarks), %zu streets",
                  fsd::printable(args->out).c_str(), args->style.c_str(),
                  static_cast<unsigned long long>(config.seed), config.size_m, config.size_m,
                  world.buildings.size(), landmarks, world.streets.size());
    fsd::tools::printLine(line);
  });
}

}  // namespace

FSDVLN_COMMAND("world", 10, setupWorldGenerate);
