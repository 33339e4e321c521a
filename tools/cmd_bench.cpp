// `fsdvln bench SUITE`: one subcommand per suite of the bench registry (bench/suite.h), all with
// the same flags, so that a new suite needs nothing here.
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>

#include "bench/suite.h"
#include "core/files.h"
#include "tools/command.h"
#include "tools/outputs.h"

namespace {

void addSuite(CLI::App& parent, const fsd::bench::Suite& suite) {
  struct Args {
    bool json = false;
    bool quick = false;
    int repeats = 0;
    std::string out;
    std::vector<std::string> world_files;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(suite.name, suite.help);
  cmd->add_flag("--json", args->json, "print fsdvln.bench/1 JSON instead of a table");
  cmd->add_option("--repeats", args->repeats, "repeats per figure (default: each figure's own)")
      ->check(CLI::Range(1, 100000));
  cmd->add_flag("--quick", args->quick, "few repeats and small inputs: a smoke test, not figures");
  cmd->add_option("--out", args->out, "also write the JSON to this file");
  if (suite.takes_world_files) {
    cmd->add_option("--world", args->world_files,
                    "world file to measure instead of the shipped ones (repeatable)");
  }
  cmd->callback([args, run = suite.run] {
    if (!args->out.empty()) fsd::tools::checkOutputFile(args->out);
    fsd::bench::BenchOptions options;
    options.repeats = args->repeats;
    options.quick = args->quick;
    options.world_files = args->world_files;
    const auto results = run(options);
    const std::string json = fsd::bench::benchJson(results);
    std::cout << (args->json ? json : fsd::bench::benchTable(results)) << std::flush;
    if (!args->out.empty()) fsd::writeFileAtomic(args->out, json);
  });
}

void setupBench(CLI::App& parent) {
  for (const fsd::bench::Suite& suite : fsd::bench::suites()) addSuite(parent, suite);
}

}  // namespace

FSDVLN_COMMAND("bench", 10, setupBench);
