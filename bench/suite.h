// The registry of bench suites. Each suite file registers itself, so that a new suite (`bench
// agent`, say) is one new file in bench/ and tools/cmd_bench.cpp gives it its subcommand:
//
//   FSDVLN_BENCH_SUITE(50, "agent", "What it measures, for --help", benchAgent);
//
// The bench target is an object library so that no registration is dropped at link time.
#pragma once

#include <string>
#include <vector>

#include "bench/bench.h"

namespace fsd::bench {

using SuiteFn = std::vector<BenchResult> (*)(const BenchOptions& options);

struct Suite {
  int order = 0;     // sorts the suites in `fsdvln bench --help`
  std::string name;  // the subcommand: `fsdvln bench NAME`
  std::string help;  // its one-line help
  SuiteFn run = nullptr;
  bool takes_world_files = false;  // offers --world FILE (BenchOptions::world_files)
};

// Called from a static initialiser; throws std::logic_error for a name registered twice.
bool registerSuite(Suite suite);
// Every registered suite, by `order`.
std::vector<Suite> suites();
// The suite called `name`; nullptr when there is none.
const Suite* findSuite(const std::string& name);

}  // namespace fsd::bench

#define FSDVLN_BENCH_CONCAT_INNER(a, b) a##b
#define FSDVLN_BENCH_CONCAT(a, b) FSDVLN_BENCH_CONCAT_INNER(a, b)
// FSDVLN_BENCH_SUITE(order, name, help, run[, takes_world_files])
#define FSDVLN_BENCH_SUITE(...)                                        \
  static const bool FSDVLN_BENCH_CONCAT(fsdvlnBenchSuite_, __LINE__) = \
      ::fsd::bench::registerSuite(::fsd::bench::Suite{__VA_ARGS__})
