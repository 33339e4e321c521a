#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <optional>

#include "core/error.h"
#include "instructions/dataset.h"
#include "tools/command.h"
#include "tools/parse_args.h"

namespace {

void setupDatasetVerify(CLI::App& parent) {
  struct Args {
    std::string dir, split;
    int threads = 2;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "verify",
      "Replay every reference through the simulator: SR, collisions, pose mismatches "
      "(exit 1 if any episode fails)");
  cmd->add_option("DIR", args->dir, "data set folder (from dataset build)")->required();
  cmd->add_option("--split", args->split, "train, val_seen or val_unseen (default: all)")
      ->check(fsd::tools::oneOf(
          {std::begin(fsd::instructions::kSplitNames), std::end(fsd::instructions::kSplitNames)}));
  cmd->add_option("--threads", args->threads, "worker threads")
      ->default_val(2)
      ->check(fsd::tools::integerFrom(1, 64));
  cmd->callback([args] {
    std::optional<std::string> split;
    if (!args->split.empty()) split = args->split;
    auto report = fsd::instructions::verifyDataset(args->dir, split, args->threads);
    // A failure line starts with the episode's id, from the data set's files: a newline in it
    // would start a line of its own, which printing line by line cannot undo.
    for (auto& v : report) {
      for (std::string& f : v.failures) f = fsd::printable(f, 400);
    }
    fsd::tools::printText(fsd::instructions::verificationText(report));
    long long failed = 0, total = 0;
    for (const auto& v : report) {
      total += v.episodes;
      failed += v.failed;
    }
    if (failed > 0) {
      throw fsd::Error(args->dir + ": " + std::to_string(failed) + " of " + std::to_string(total) +
                       " episodes failed verification");
    }
  });
}

}  // namespace

FSDVLN_COMMAND("dataset", 30, setupDatasetVerify);
