#include <CLI/CLI.hpp>

#include "agent/bench_nn.h"
#include "tools/bench_command.h"
#include "tools/command.h"

namespace {

void setupBenchNn(CLI::App& parent) {
  fsd::tools::addBenchCommand(parent, "nn",
                              "Neural core on one core: DiT training GFLOP/s, fast-system inference ms",
                              fsd::agent::benchNn);
}

}  // namespace

FSDVLN_COMMAND("bench", 40, setupBenchNn);
