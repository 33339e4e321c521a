// `fsdvln eval merge DIR... --out OUT`: the shard folders of `fsdvln eval --shard I/N` into the
// evaluation folder one run writes. A subcommand of `eval` (tools/cmd_eval.cpp makes `eval`
// take at most one), added once `eval` exists: registered at the top level after it (order 46
// after eval's 45) and attached to it. The work is agent/eval's (merge.h).
#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "agent/eval/merge.h"
#include "core/text.h"
#include "tools/command.h"
#include "tools/parse_args.h"

namespace {

void setupEvalMerge(CLI::App& parent) {
  CLI::App* eval = parent.get_subcommand("eval");
  auto config = std::make_shared<fsd::agent::eval::MergeConfig>();
  CLI::App* cmd = eval->add_subcommand(
      "merge",
      "Put the shard folders of `fsdvln eval --shard I/N` (every shard once) together into the "
      "evaluation folder one run over every episode writes, byte for byte");
  cmd->add_option("DIR", config->shards,
                  "the shard folders, one per shard, in any order (each checked to belong to the "
                  "same evaluation)")
      ->required();
  cmd->add_option("--out", config->out, "the evaluation folder to write")->required();
  cmd->add_flag(
      "--force", config->force,
      "replace an earlier evaluation in --out (only an evaluation, see the --force rule)");
  cmd->callback([config, eval] {
    // `eval --threads 2 merge ...`: the evaluation's flags mean nothing to a merge.
    for (const CLI::Option* o : eval->get_options()) {
      if (o->count() > 0 && o->get_name() != "--help") {
        throw fsd::tools::FlagError(o->get_name() +
                                    ": a flag of the evaluation itself; eval merge takes "
                                    "DIR... --out OUT [--force]");
      }
    }
    const auto report = fsd::agent::eval::mergeShards(*config);
    fsd::tools::printLine(fsd::printable("eval merge: " + report.summary));
  });
}

}  // namespace

FSDVLN_COMMAND("", 46, setupEvalMerge);
