#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <optional>

#include "core/error.h"
#include "instructions/dataset.h"
#include "tools/command.h"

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
  cmd->add_option("--split", args->split, "train, val_seen or val_unseen (default: all)");
  cmd->add_option("--threads", args->threads, "worker threads")->default_val(2);
  cmd->callback([args] {
    std::optional<std::string> split;
    if (!args->split.empty()) split = args->split;
    if (args->threads < 1 || args->threads > 64) {
      throw fsd::Error("--threads: expected 1 to 64, got " + std::to_string(args->threads));
    }
    const auto report = fsd::instructions::verifyDataset(args->dir, split, args->threads);
    std::cout << fsd::instructions::verificationText(report) << std::flush;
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
