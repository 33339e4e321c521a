#include <CLI/CLI.hpp>
#include <memory>

#include "agent/bench_render.h"
#include "tools/bench_command.h"
#include "tools/command.h"

namespace {

void setupBenchRender(CLI::App& parent) {
  auto files = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = fsd::tools::addBenchCommand(
      parent, "render",
      "First-person rendering per shipped world: frames/s at 224x224 and 512x512 with read-back, "
      "upload time, triangles (llvmpipe threads: LP_NUM_THREADS)",
      [files](const fsd::agent::BenchOptions& options) {
        return fsd::agent::benchRender(options, *files);
      });
  cmd->add_option("--world", *files,
                  "world file to measure instead of the shipped ones (repeatable)");
}

}  // namespace

FSDVLN_COMMAND("bench", 30, setupBenchRender);
