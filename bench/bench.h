// The harness of `fsdvln bench SUITE`: one result per figure, the value a median over repeats,
// printed as a table or as `fsdvln.bench/1` JSON (DESIGN.md). Suites live one per file in bench/
// and join the command through bench/suite.h; timing is done here, never in tests.
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include <variant>
#include <vector>

#include "worlds/camera.h"
#include "worlds/world.h"

namespace fsd::bench {

struct BenchParam {
  // The JSON types a figure's parameters take: a count, a measure, a word, a size [w, h].
  // Integers and reals stay apart so that 300 and 300.0 print as they were given.
  using Value = std::variant<long long, double, std::string, std::vector<long long>>;
  std::string key;
  Value value;
};

struct BenchResult {
  std::string name;  // e.g. "worlds.generate_ms"
  double value = 0;  // the median
  std::string unit;  // "ms", "us", "frames/s", "GFLOP/s", ...
  int repeats = 0;
  std::vector<BenchParam> params;
};

struct BenchOptions {
  int repeats = 0;     // 0: each figure's own default
  bool quick = false;  // fewer repeats and smaller inputs, for smoke tests of the command
  std::vector<std::string> world_files;  // --world, for the suites that take it
  int repeatsOr(int fallback) const { return repeats > 0 ? repeats : (quick ? 3 : fallback); }
};

BenchParam param(const std::string& key, double value);
BenchParam param(const std::string& key, long long value);
BenchParam param(const std::string& key, int value);
BenchParam param(const std::string& key, const std::string& value);
BenchParam param(const std::string& key, const char* value);
BenchParam param(const std::string& key, std::vector<long long> value);

double median(std::vector<double> values);

// Runs `work` `repeats` times and returns each run's wall time in milliseconds.
std::vector<double> timeRepeats(int repeats, const std::function<void()>& work);
// The same, and each run's CPU time of the calling thread in `cpuMs`: the machine is shared, and
// another process's load inflates thread CPU time far less than wall time.
std::vector<double> timeRepeatsCpu(int repeats, const std::function<void()>& work,
                                   std::vector<double>& cpuMs);

// Pose i of `frames` on a loop through the city at rooftop height, looking ahead along it and
// swaying a little, so that every frame sees a different part of the world.
worlds::Pose flightPose(const worlds::Bounds& bounds, int i, int frames);

struct BenchWorld {
  std::string name;  // "demo", "downtown", ... or a file's stem
  worlds::World world;
};

// The worlds a suite measures: `files` when given, else the shipped examples (demo and one per
// style; a style without a file is skipped) from $FSDVLN_EXAMPLES, ./worlds/examples (or a
// parent's), or the source tree; only the first with `quick`. Throws fsd::Error naming `suite`
// when there are none.
std::vector<BenchWorld> exampleBenchWorlds(const std::vector<std::string>& files, bool quick,
                                           const std::string& suite);

// A file of the repository (models/..., bench/episodes/...), found beside the examples above.
std::string repositoryFile(const std::string& rel);

// `fsdvln.bench/1`: {schema, build {native, compiler}, results: [...]}, ending in a newline.
std::string benchJson(const std::vector<BenchResult>& results);
// The same figures as an aligned table, then a line naming the build.
std::string benchTable(const std::vector<BenchResult>& results);

}  // namespace fsd::bench
