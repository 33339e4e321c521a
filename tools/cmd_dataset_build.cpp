#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>

#include "core/error.h"
#include "instructions/dataset.h"
#include "tools/command.h"
#include "tools/parse_args.h"
#include "tools/progress.h"

namespace {

void setupDatasetBuild(CLI::App& parent) {
  struct Args {
    fsd::instructions::DatasetConfig config;  // --unseen-style is parsed into it
    std::string unseen{fsd::worlds::toString(config.unseen_style)};
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  fsd::instructions::DatasetConfig& config = args->config;
  CLI::App* cmd = parent.add_subcommand(
      "build",
      "Plan expert paths, write instructions and split them into train/val_seen/val_unseen");
  cmd->add_option("--worlds", config.worlds, "world files (fsdvln.world/1)")
      ->required()
      ->expected(1, -1);
  cmd->add_option("--episodes", config.episodes, "episodes in all splits together")
      ->capture_default_str();
  cmd->add_option("--seed", config.seed, "random seed: the same command gives the same bytes")
      ->capture_default_str();
  cmd->add_option("--unseen-style", args->unseen,
                  "style whose worlds make val_unseen, never training")
      ->capture_default_str();
  cmd->add_option("--val-seen-fraction", config.val_seen_fraction,
                  "share of episodes held out in training worlds")
      ->capture_default_str();
  cmd->add_option("--val-unseen-fraction", config.val_unseen_fraction,
                  "share of episodes in unseen-style worlds")
      ->capture_default_str();
  cmd->add_option("--threads", config.threads, "worker threads (the result does not depend on it)")
      ->capture_default_str()
      ->check(fsd::tools::integerFrom(1, 64));
  cmd->add_flag("--force", config.force, "replace an existing output folder");
  cmd->add_flag("--quiet", args->quiet, "no progress bar");
  cmd->add_option("--out", config.out, "output folder (must not exist unless --force)")->required();
  cmd->callback([args] {
    fsd::instructions::DatasetConfig c = args->config;
    const auto style = fsd::worlds::parseStyle(args->unseen);
    if (!style) {
      throw fsd::tools::FlagError("--unseen-style: expected one of " + fsd::worlds::styleWords() +
                                  ", got \"" + fsd::printable(args->unseen, 200) + "\"");
    }
    c.unseen_style = *style;
    fsd::tools::ProgressBar bar("building");
    fsd::instructions::ProgressFn progress;
    if (!args->quiet) progress = [&bar](long long d, long long t) { bar(d, t); };
    const auto t0 = std::chrono::steady_clock::now();
    // buildDataset checks its config before it reads or writes anything.
    const auto s = fsd::tools::fieldsAsFlags(
        {{"--episodes", "--episodes"},
         {"split fractions", "--val-seen-fraction + --val-unseen-fraction"}},
        [&] { return fsd::instructions::buildDataset(c, progress); });
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (const auto& w : s.warnings) fsd::warn(w);
    char line[512];
    std::snprintf(line, sizeof line,
                  "%s: %lld train, %lld val_seen, %lld val_unseen episodes; vocabulary %zu tokens; "
                  "%lld attempts; %.1f s",
                  fsd::printable(c.out).c_str(), s.counts[0], s.counts[1], s.counts[2],
                  s.vocab_size, s.counters.attempts, secs);
    fsd::tools::printLine(line);
  });
}

}  // namespace

FSDVLN_COMMAND("dataset", 10, setupDatasetBuild);
