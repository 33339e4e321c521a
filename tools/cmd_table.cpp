// `fsdvln table latency`: the paper's Tables 2 and 3 (agent/eval/latency.h).
#include <CLI/CLI.hpp>
#include <iostream>

#include "agent/eval/latency.h"
#include "agent/eval/results_tables.h"
#include "core/error.h"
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

// `fsdvln table 1` and `fsdvln table 4` (agent/eval/results_tables.h).
void setupResultsTable(CLI::App& parent, int table) {
  struct Args {
    fsd::agent::eval::ResultsConfig config;
    std::vector<std::string> models, evals, rows, splits;
    std::optional<long long> limit;
    std::string metrics = "textbook";
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  auto& c = args->config;
  const std::string n = std::to_string(table);
  CLI::App* cmd = parent.add_subcommand(
      n, table == 1
             ? "Table 1: the baselines (random, seq2seq, cma, reactive, blind), fsd lockstep "
               "and async, and the oracle, on val_seen and val_unseen"
             : "Table 4: fsd with action chunks of H = 1, 2 and 4 (fsd-default, fsd-h2, "
               "fsd-h4), on val_seen and val_unseen");
  cmd->add_option("--data", c.data, "the data set folder (SPLIT.jsonl for each split)")->required();
  cmd->add_option("--models", c.models, "the folder of the rows' model files")
      ->capture_default_str();
  cmd->add_option("--model", args->models, "ROW=FILE: this row's model file instead (repeatable)");
  cmd->add_option("--rows", args->rows, "only these rows, comma-separated (default: all)")
      ->delimiter(',');
  cmd->add_option("--eval", args->evals,
                  "ROW=DIR: an evaluation made elsewhere (DIR/episodes.jsonl, as fsdvln eval "
                  "writes it, of the first N episodes of one split) as a row after the table's "
                  "own; once per split (repeatable)");
  cmd->add_option("--splits", args->splits,
                  "the splits, comma-separated (default: "
                  "val_seen,val_unseen)")
      ->delimiter(',');
  cmd->add_option("--limit", args->limit, "the first N episodes of each split")
      ->check(fsd::tools::integerFrom(1, 1000000000));
  cmd->add_option("--seed", c.seed, "episode i flies with the seed mixSeed(S, i)")
      ->capture_default_str();
  cmd->add_option("--metrics", args->metrics,
                  "metrics convention: textbook, aerialvln, openfly, citynav, traveluav")
      ->capture_default_str();
  if (table == 1)
    cmd->add_option("--time-scale", c.time_scale,
                    "the async row: wall seconds per simulated second of flight")
        ->check(fsd::tools::positiveNumber())
        ->capture_default_str();
  cmd->add_option("--threads", c.threads, "episodes in parallel (the async row: one at a time)")
      ->check(fsd::tools::integerFrom(1, 256))
      ->capture_default_str();
  cmd->add_option("--out", c.out, "folder to create: table" + n + ".md, .csv, .json, runs/")
      ->required();
  cmd->add_flag("--force", c.force, "replace an earlier table folder");
  cmd->add_flag("--quiet", args->quiet, "no progress lines");
  cmd->callback([args, table] {
    auto config = args->config;
    config.limit = args->limit;
    config.rows = args->rows;
    if (!args->splits.empty()) config.splits = args->splits;
    config.convention = fsd::tools::asFlagError(
        "--metrics", [&] { return fsd::sim::requireConvention(args->metrics); });
    // ROW=VALUE of --model and --eval: a malformed one is a flag error (exit 2).
    auto split = [](const char* flag, const char* shape, const std::string& m) {
      const auto eq = m.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == m.size())
        fsd::tools::asFlagError(flag, [&]() -> int {
          throw fsd::Error(std::string("expected ") + shape + ", got \"" + m + "\"");
        });
      return std::make_pair(m.substr(0, eq), m.substr(eq + 1));
    };
    for (const std::string& m : args->models) {
      const auto [row, file] = split("--model", "ROW=FILE", m);
      config.model[row] = file;
    }
    for (const std::string& e : args->evals) {
      const auto [row, dir] = split("--eval", "ROW=DIR", e);
      config.external.push_back({row, dir});
    }
    const auto report = fsd::agent::eval::resultsTable(table, config, [&](const std::string& l) {
      if (!args->quiet) std::cerr << "table " << table << ": " << l << "\n";
    });
    fsd::tools::printText(report.markdown);
  });
}

void setupTable1(CLI::App& parent) {
  setupResultsTable(parent, 1);
}
void setupTable4(CLI::App& parent) {
  setupResultsTable(parent, 4);
}

}  // namespace

FSDVLN_COMMAND("table", 10, setupTableLatency);
FSDVLN_COMMAND("table", 1, setupTable1);
FSDVLN_COMMAND("table", 4, setupTable4);
