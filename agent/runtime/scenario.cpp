#include "agent/runtime/scenario.h"

#include <string>

namespace fsd::agent {

sim::ResolvedEpisode resolveEpisode(const Scenario& scenario) {
  std::optional<sim::Episode> base;
  if (scenario.episode) {
    base = sim::loadEpisode(scenario.episode->file_path, scenario.episode->index);
  }
  sim::EpisodeOverrides o;
  if (scenario.world) {
    o.world = *scenario.world;
    o.world_path = scenario.world_path;
  } else if (scenario.generate) {
    o.world = "generated:" + std::string(worlds::toString(scenario.generate->style)) + ":" +
              std::to_string(scenario.generate->seed);
  }
  o.start = scenario.start;
  o.instruction = scenario.instruction;
  o.goal = scenario.goal;
  o.max_steps = scenario.max_steps;
  return sim::resolveEpisode(std::move(base), o);
}

}  // namespace fsd::agent
