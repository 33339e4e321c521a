// `fsdvln table latency`: the paper's Tables 2 and 3 (agent/eval/latency.h).
#include <CLI/CLI.hpp>
#include <iostream>

#include "agent/eval/latency.h"
#include "tools/command.h"
#include "tools/parse_args.h"

namespace {

void setupTableLatency(CLI::App& parent) {
  auto c = std::make_shared<fsd::agent::eval::LatencyConfig>();
  auto quiet = std::make_shared<bool>(false);
  CLI::App* cmd = parent.add_subcommand(
      "latency",
      "Tables 2 and 3: per-action latency and total decision time of the fsd model, lockstep "
      "beside async (without and with --fresh) beside virtual, over the first N episodes");
  cmd->add_option("--data", c->data, "episode file (a data set split)")->required();
  cmd->add_option("--model", c->model, "the fsd model file")->required();
  cmd->add_option("--out", c->out, "folder to create: latency.md, table2.csv, table3.csv, runs/")
      ->required();
  cmd->add_option("--limit", c->limit, "the first N episodes")
      ->check(fsd::tools::integerFrom(1, 100000000))
      ->capture_default_str();
  cmd->add_option("--time-scale", c->time_scale,
                  "async: wall seconds per simulated second of flight")
      ->check(fsd::tools::positiveNumber())
      ->capture_default_str();
  cmd->add_option("--threads", c->threads, "lockstep and virtual episodes in parallel")
      ->check(fsd::tools::integerFrom(1, 256))
      ->capture_default_str();
  cmd->add_option("--seed", c->seed, "episode i flies with the seed mixSeed(S, i)");
  cmd->add_flag("--force", c->force, "replace an earlier latency folder");
  cmd->add_flag("--quiet", *quiet, "no progress lines");
  cmd->callback([c, quiet] {
    const auto report = fsd::agent::eval::latencyTables(*c, [&](const std::string& line) {
      if (!*quiet) std::cerr << "table latency: " << line << "\n";
    });
    fsd::tools::printText(report.markdown);
  });
}

}  // namespace

FSDVLN_COMMAND("table", 10, setupTableLatency);
