#include "agent/runtime/policy.h"

#include <map>
#include <mutex>

#include "core/error.h"

namespace fsd::agent {

std::optional<sim::Action> ScriptPolicy::act(const Observation&) {
  if (next_ >= actions_.size()) return std::nullopt;
  return actions_[next_++];
}

void OraclePolicy::reset(const sim::Episode& episode) {
  if (episode.reference_actions.empty()) {
    throw Error("oracle playback needs an episode with reference_actions" +
                (episode.episode_id.empty()
                     ? std::string()
                     : " (episode \"" + episode.episode_id + "\" has none)"));
  }
  actions_ = episode.reference_actions;
  next_ = 0;
}

std::optional<sim::Action> OraclePolicy::act(const Observation&) {
  if (next_ >= actions_.size()) return std::nullopt;
  return actions_[next_++];
}

namespace {

struct Registry {
  std::mutex mutex;
  std::map<std::string, PolicyFactory> factories;  // sorted, so that messages list names in order
};

// Built on first use: policies register from static initialisers in any order.
Registry& registry() {
  static Registry r;
  return r;
}

std::unique_ptr<Policy> makeScript(const PolicyOptions& options) {
  if (!options.script) throw Error("policy 'script' needs a `script` of actions");
  return std::make_unique<ScriptPolicy>(*options.script);
}

const bool kScriptRegistered = registerPolicy("script", makeScript);
const bool kOracleRegistered =
    registerPolicy("oracle", [](const PolicyOptions&) { return std::make_unique<OraclePolicy>(); });

}  // namespace

bool registerPolicy(const std::string& name, PolicyFactory factory) {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  if (!r.factories.emplace(name, std::move(factory)).second) {
    throw Error("policy '" + name + "' is registered twice");
  }
  return true;
}

std::unique_ptr<Policy> makePolicy(const std::string& name, const PolicyOptions& options) {
  PolicyFactory factory;
  {
    Registry& r = registry();
    std::lock_guard<std::mutex> lock(r.mutex);
    const auto it = r.factories.find(name);
    if (it != r.factories.end()) factory = it->second;
  }
  if (!factory) {
    std::string valid;
    for (const std::string& n : policyNames()) valid += (valid.empty() ? "" : ", ") + n;
    throw Error("unknown policy '" + name + "' (valid: " + valid + ")");
  }
  return factory(options);
}

std::vector<std::string> policyNames() {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& entry : r.factories) names.push_back(entry.first);
  return names;
}

}  // namespace fsd::agent
