#include "sim/episode.h"

namespace fsd::sim {

ResolvedEpisode resolveEpisode(std::optional<Episode> base, const EpisodeOverrides& overrides) {
  ResolvedEpisode r;
  r.has_goal = base.has_value();
  if (base) r.episode = std::move(*base);
  Episode& e = r.episode;
  if (overrides.world) {
    e.world = *overrides.world;
    e.world_path = overrides.world_path;
  }
  if (overrides.start) e.start = *overrides.start;
  if (overrides.instruction) e.instruction = *overrides.instruction;
  if (overrides.goal) {
    e.goal = *overrides.goal;
    r.has_goal = true;
  } else if (overrides.goal_radius_m && r.has_goal) {
    e.goal.radius_m = *overrides.goal_radius_m;
  }
  if (overrides.max_steps) e.max_steps = *overrides.max_steps;
  return r;
}

}  // namespace fsd::sim
