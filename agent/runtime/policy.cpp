#include "agent/runtime/policy.h"

#include "core/error.h"

namespace fsd::agent {

std::optional<sim::Action> ScriptPolicy::act(const Observation&) {
  if (next_ >= actions_.size()) return std::nullopt;
  return actions_[next_++];
}

void OraclePolicy::reset(const EpisodeContext& context) {
  if (!context.episode || context.episode->reference_actions.empty()) {
    throw Error("oracle playback needs an episode with reference_actions" +
                (context.episode ? " (episode \"" + context.episode->episode_id + "\" has none)"
                                 : std::string()));
  }
  actions_ = context.episode->reference_actions;
  next_ = 0;
}

std::optional<sim::Action> OraclePolicy::act(const Observation&) {
  if (next_ >= actions_.size()) return std::nullopt;
  return actions_[next_++];
}

}  // namespace fsd::agent
