// `fsdvln bench safety`: the safety shield's cost per decision (safety.shield_us), what it adds
// to every step of a shielded flight: the swept check and the exact clearance along the proposed
// move, and the alternatives when that move is refused. Measured per shipped world on the
// decisions of random flights (40 random actions each) from the starts of the scenario
// families (instructions/scenarios.h, 10 episodes of each family the world has), so that a large
// share of the moves are near walls and many are refused, as in a safety campaign (and
// safety.shield_refused_us: the refused decisions alone, alternatives included); once with the
// default shield, once widened for the declared faults of docs/safety.md (noise and wind, whose
// drift checks cost more). Params: decisions, the share refused, faults. --quick: the first two
// example worlds, 3 repeats.
#include <cmath>

#include "agent/runtime/shield.h"
#include "bench/suite.h"
#include "core/random.h"
#include "instructions/scenarios.h"
#include "sim/simulator.h"

namespace fsd::bench {
namespace {

struct Decision {
  sim::StepRecord at;
  sim::Action proposed;
};

// The decisions a shielded random flight meets, from each scenario start.
std::vector<Decision> decisions(sim::Simulator& simulator, const agent::ShieldConfig& config) {
  std::vector<Decision> out;
  instructions::ScenarioGenerator generator(simulator);
  Rng rng(17);
  for (instructions::Family f : instructions::allFamilies()) {
    if (!generator.available(f)) continue;
    for (std::uint64_t seed = 0; seed < 10; ++seed) {
      const auto e = generator.build(f, seed);
      if (!e) continue;
      simulator.reset(*e);
      for (int k = 0; k < 40 && !simulator.done(); ++k) {
        const auto proposed = static_cast<sim::Action>(rng.integer(1, 7));
        out.push_back({simulator.last(), proposed});
        simulator.step(agent::shieldMove(simulator, config, simulator.last(), proposed).action);
      }
    }
  }
  return out;
}

std::vector<BenchResult> benchSafety(const BenchOptions& options) {
  const int repeats = options.repeatsOr(11);
  std::vector<BenchResult> results;
  std::vector<BenchWorld> worlds = exampleBenchWorlds({}, false, "safety");
  if (options.quick) worlds.resize(std::min<std::size_t>(worlds.size(), 2));
  const std::string declared = "noise:pos=0.2,yaw=2;wind:speed=0.3,dir=45,gust=0.2";
  for (const BenchWorld& w : worlds) {
    sim::Simulator simulator(w.world);
    for (const std::string& faults : {std::string("none"), declared}) {
      agent::ShieldConfig config;
      config.faults = agent::parseFaultSpec(faults);
      const std::vector<Decision> ds = decisions(simulator, config);
      if (ds.empty()) continue;
      long long refused = 0;
      const auto ms = timeRepeats(repeats, [&] {
        refused = 0;
        for (const Decision& d : ds)
          refused +=
              agent::shieldMove(simulator, config, d.at, d.proposed).intervention.has_value();
      });
      const double share = std::round(1e4 * double(refused) / double(ds.size())) / 1e4;
      results.push_back(
          {"safety.shield_us",
           median(ms) * 1000.0 / double(ds.size()),
           "us",
           repeats,
           {param("world", w.name), param("decisions", static_cast<long long>(ds.size())),
            param("refused", share), param("faults", faults)}});
      // The refused decisions alone: the proposed move and the alternatives tried.
      std::vector<Decision> hard;
      for (const Decision& d : ds)
        if (agent::shieldMove(simulator, config, d.at, d.proposed).intervention) hard.push_back(d);
      if (hard.empty()) continue;
      const auto hardMs = timeRepeats(repeats, [&] {
        for (const Decision& d : hard) agent::shieldMove(simulator, config, d.at, d.proposed);
      });
      results.push_back(
          {"safety.shield_refused_us",
           median(hardMs) * 1000.0 / double(hard.size()),
           "us",
           repeats,
           {param("world", w.name), param("decisions", static_cast<long long>(hard.size())),
            param("faults", faults)}});
    }
  }
  return results;
}

}  // namespace

FSDVLN_BENCH_SUITE(60, "safety",
                   "The safety shield's cost per decision on random flights from the scenario "
                   "families' starts (microseconds)",
                   benchSafety);

}  // namespace fsd::bench
