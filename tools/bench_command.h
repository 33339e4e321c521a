// The shared shape of every `fsdvln bench SUITE` subcommand: --json, --repeats, --quick, --out.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "agent/bench.h"

namespace CLI {
class App;
}

namespace fsd::tools {

using BenchSuiteFn = std::function<std::vector<agent::BenchResult>(const agent::BenchOptions&)>;

// Adds `bench NAME` under `parent`, running `suite` and printing its figures.
CLI::App* addBenchCommand(CLI::App& parent, const std::string& name, const std::string& help,
                          BenchSuiteFn suite);

}  // namespace fsd::tools
