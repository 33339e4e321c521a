// `fsdvln bench worlds`: how long the city generator takes per style (worlds.generate_ms) and
// how long validating the default downtown city takes (worlds.validate_ms). Default 21 repeats
// per figure; --quick uses a 300 m city and 3 repeats.
#include "bench/suite.h"
#include "worlds/generator.h"
#include "worlds/world_json.h"

namespace fsd::bench {
namespace {

std::vector<BenchResult> benchWorlds(const BenchOptions& options) {
  const int repeats = options.repeatsOr(21);
  const double size = options.quick ? 300 : 600;
  const std::uint64_t seed = 1;
  std::vector<BenchResult> results;
  for (worlds::Style style : worlds::kAllStyles) {
    worlds::GeneratorConfig config;
    config.style = style;
    config.seed = seed;
    config.size_m = size;
    std::size_t buildings = 0;
    const auto ms =
        timeRepeats(repeats, [&] { buildings = worlds::generateWorld(config).buildings.size(); });
    results.push_back({"worlds.generate_ms",
                       median(ms),
                       "ms",
                       repeats,
                       {param("style", std::string(worlds::toString(style))),
                        param("seed", static_cast<long long>(seed)), param("size", size),
                        param("buildings", static_cast<long long>(buildings))}});
  }
  worlds::GeneratorConfig config;
  config.seed = seed;
  config.size_m = size;
  const worlds::World city = worlds::generateWorld(config);
  const auto ms = timeRepeats(repeats, [&] { worlds::validateWorld(city, "bench"); });
  results.push_back(
      {"worlds.validate_ms",
       median(ms),
       "ms",
       repeats,
       {param("style", "downtown"), param("seed", static_cast<long long>(seed)),
        param("size", size), param("buildings", static_cast<long long>(city.buildings.size()))}});
  return results;
}

}  // namespace

FSDVLN_BENCH_SUITE(10, "worlds", "City generation per style and world validation (milliseconds)",
                   benchWorlds);

}  // namespace fsd::bench
