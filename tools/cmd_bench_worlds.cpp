#include <CLI/CLI.hpp>

#include "agent/bench_worlds.h"
#include "tools/bench_command.h"
#include "tools/command.h"

namespace {

void setupBenchWorlds(CLI::App& parent) {
  fsd::tools::addBenchCommand(parent, "worlds",
                              "City generation per style and world validation (milliseconds)",
                              fsd::agent::benchWorlds);
}

}  // namespace

FSDVLN_COMMAND("bench", 10, setupBenchWorlds);
