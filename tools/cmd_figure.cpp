// `fsdvln figure loss`: the training loss curves of runs side by side (the paper's Figure 5).
#include <CLI/CLI.hpp>

#include "agent/train/loss_figure.h"
#include "tools/command.h"
#include "tools/outputs.h"
#include "tools/parse_args.h"

namespace {

void setupFigureLoss(CLI::App& parent) {
  namespace train = fsd::agent::train;
  struct Args {
    std::vector<std::string> runs;
    std::string out, stage = "all";
    bool log = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "loss",
      "Training loss curves of runs side by side, raw and trend, with their final loss and "
      "oscillation (the paper's Figure 5)");
  cmd->add_option("RUN", args->runs, "run folders (each with the trainer's loss.csv)")
      ->required()
      ->expected(1, -1);
  cmd->add_option("--out", args->out, "the PNG to write")->required();
  cmd->add_option("--stage", args->stage, "the stage to draw: 1, 2 or all")
      ->capture_default_str()
      ->check(fsd::tools::oneOf({"1", "2", "all"}));
  cmd->add_flag("--log", args->log, "a log y axis (every loss must be > 0)");
  cmd->callback([args] {
    fsd::tools::checkOutputFile(args->out);
    train::LossFigureConfig config;
    config.stage = *train::parseStageFilter(args->stage);
    config.log_y = args->log;
    std::vector<train::LossRun> runs;
    for (const std::string& dir : args->runs) runs.push_back(train::loadLossRun(dir, config.stage));
    const auto summaries = train::writeLossFigure(runs, config, args->out);
    std::string text;
    for (std::size_t i = 0; i < runs.size(); ++i)
      text += train::lossSummaryLine(runs[i], summaries[i]) + "\n";
    fsd::tools::printText(text + "wrote " + args->out + "\n");
  });
}

}  // namespace

FSDVLN_COMMAND("figure", 10, setupFigureLoss);
