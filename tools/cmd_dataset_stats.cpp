#include <CLI/CLI.hpp>
#include <iostream>

#include "instructions/dataset.h"
#include "tools/command.h"
#include "tools/outputs.h"

namespace {

void setupDatasetStats(CLI::App& parent) {
  struct Args {
    std::string dir, png;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "stats",
      "Trajectory-length and action-count histograms (the paper's Figure 3), instruction and "
      "vocabulary statistics");
  cmd->add_option("DIR", args->dir, "data set folder (from dataset build)")->required();
  cmd->add_option("--out", args->png, "also draw the histograms into this PNG");
  cmd->callback([args] {
    if (!args->png.empty()) fsd::tools::checkOutputFile(args->png);
    const auto s = fsd::instructions::datasetStatistics(args->dir);
    fsd::tools::printText(fsd::instructions::statisticsText(s));
    if (!args->png.empty()) {
      fsd::instructions::writeStatisticsPng(s, args->png);
      fsd::tools::printText("wrote " + args->png + "\n");
    }
  });
}

}  // namespace

FSDVLN_COMMAND("dataset", 20, setupDatasetStats);
