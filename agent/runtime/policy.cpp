#include "agent/runtime/policy.h"

#include <map>
#include <mutex>

#include "core/error.h"

namespace fsd::agent {

std::optional<sim::Action> ScriptPolicy::act(const Observation&) {
  if (next_ >= actions_.size()) return std::nullopt;
  return actions_[next_++];
}

PolicyContext policyContext(const sim::ResolvedEpisode& episode) {
  PolicyContext c;
  c.instruction = episode.episode.instruction;
  c.start = episode.episode.start;
  c.max_steps = episode.episode.max_steps;
  return c;
}

OraclePolicy::OraclePolicy(std::vector<sim::Action> reference_actions,
                           const std::string& episode_id)
    : actions_(std::move(reference_actions)) {
  if (actions_.empty()) {
    throw Error(
        "oracle playback needs an episode with reference_actions" +
        (episode_id.empty() ? std::string() : " (episode \"" + episode_id + "\" has none)"));
  }
}

std::optional<sim::Action> OraclePolicy::act(const Observation&) {
  if (next_ >= actions_.size()) return std::nullopt;
  return actions_[next_++];
}

namespace {

struct Registry {
  std::mutex mutex;
  std::map<std::string, PolicyFactory> factories;  // sorted, so that messages list names in order
  std::map<std::string, PolicyLoader> loaders;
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
std::unique_ptr<Policy> makeOracle(const PolicyOptions& options) {
  return std::make_unique<OraclePolicy>(
      options.reference_actions.value_or(std::vector<sim::Action>{}), options.episode_id);
}

const bool kOracleRegistered = registerPolicy("oracle", makeOracle);

}  // namespace

bool registerPolicy(const std::string& name, PolicyFactory factory, PolicyLoader loader) {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  if (!r.factories.emplace(name, std::move(factory)).second) {
    throw Error("policy '" + name + "' is registered twice");
  }
  if (loader) r.loaders.emplace(name, std::move(loader));
  return true;
}

void preparePolicy(const std::string& name, PolicyOptions& options) {
  PolicyLoader loader;
  bool known = false;
  {
    Registry& r = registry();
    std::lock_guard<std::mutex> lock(r.mutex);
    known = r.factories.count(name) > 0;
    const auto it = r.loaders.find(name);
    if (it != r.loaders.end()) loader = it->second;
  }
  if (!known) makePolicy(name, options);  // the unknown-policy error
  if (loader) loader(options);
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
