#include <CLI/CLI.hpp>

#include "agent/bench_sim.h"
#include "tools/bench_command.h"
#include "tools/command.h"

namespace {

void setupBenchSim(CLI::App& parent) {
  fsd::tools::addBenchCommand(parent, "sim",
                              "Simulator core per shipped world: octree build, swept move, depth "
                              "images, clearance, steps per second",
                              fsd::agent::benchSim);
}

}  // namespace

FSDVLN_COMMAND("bench", 20, setupBenchSim);
