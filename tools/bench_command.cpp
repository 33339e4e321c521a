#include "tools/bench_command.h"

#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>

#include "core/files.h"

namespace fsd::tools {

CLI::App* addBenchCommand(CLI::App& parent, const std::string& name, const std::string& help,
                          BenchSuiteFn suite) {
  struct Args {
    bool json = false;
    bool quick = false;
    int repeats = 0;
    std::string out;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(name, help);
  cmd->add_flag("--json", args->json, "print fsdvln.bench/1 JSON instead of a table");
  cmd->add_option("--repeats", args->repeats, "repeats per figure (default: each figure's own)")
      ->check(CLI::Range(1, 100000));
  cmd->add_flag("--quick", args->quick, "few repeats and small inputs: a smoke test, not figures");
  cmd->add_option("--out", args->out, "also write the JSON to this file");
  cmd->callback([args, suite] {
    agent::BenchOptions options;
    options.repeats = args->repeats;
    options.quick = args->quick;
    const auto results = suite(options);
    const std::string json = agent::benchJson(results);
    std::cout << (args->json ? json : agent::benchTable(results)) << std::flush;
    if (!args->out.empty()) writeFileAtomic(args->out, json);
  });
  return cmd;
}

}  // namespace fsd::tools
