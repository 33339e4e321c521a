// `fsdvln safety` (docs/safety.md): a safety campaign. Adversarial scenario families
// (instructions/scenarios.h) are generated over the given worlds, seeded, into episode files;
// a policy flies every episode with the shield off, on, or both (paired: the same episode, seed
// and faults), with faults injected when declared; each flight is measured (collided, with what,
// where; least clearance along the whole path; near-miss steps; interventions; success); the
// folder gets episodes.jsonl, summary.json (fsdvln.safety/1), report.md, clearance.png,
// collisions.png, the run dumps of the worst episodes and timing.jsonl (measured, apart). The
// files but timing.jsonl are the same bytes for the same inputs, seed and any thread count.
// Budgets (a collision rate, a least clearance) make it a gate: the report says which failed.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "agent/runtime/environment.h"
#include "agent/runtime/faults.h"
#include "agent/runtime/shield.h"
#include "core/staging.h"
#include "instructions/scenarios.h"
#include "sim/metrics.h"

namespace fsd::agent::eval {

inline constexpr const char* kSafetySchema = "fsdvln.safety/1";
const FolderKind& safetyKind();

enum class ShieldMode { Off, On, Both };
const char* toString(ShieldMode mode);  // "off", "on", "both"
std::optional<ShieldMode> parseShieldMode(const std::string& word);

struct SafetyConfig {
  std::vector<std::string> worlds;             // the families' worlds
  std::vector<instructions::Family> families;  // generated over `worlds`
  std::vector<std::string> data;               // episode files flown as they are, each a
                                               // "family" named by the file's stem
  long long episodes = 100;                    // per generated family
  std::optional<long long> data_limit;         // the first N episodes of each data file
  std::string policy = "random";
  std::string model;
  std::vector<sim::Action> script;  // policy script: the actions every episode plays
  ShieldMode shield = ShieldMode::Both;
  sim::SafetyMargins margins;  // the shield's
  // The shield widens its margin by the declared move faults' bound (FaultSpec::bound).
  bool widen = true;
  FaultSpec faults;
  double near_miss_m = 1;  // a step whose move comes closer than this to a building
  int threads = 2;
  std::uint64_t seed = 0;
  // Budgets, checked on the shielded runs (the unshielded ones with --shield off).
  std::optional<double> max_collision_rate;  // per family, 0..1
  std::optional<double> min_clearance_m;     // least clearance of every flight (start included)
  int worst = 1;                             // run dumps of the worst episodes per family and
                                             // shield setting
  std::string out;
  bool force = false;
  EnvironmentConfig environment;
  sim::MetricConvention convention = sim::MetricConvention::Textbook;
  instructions::ScenarioConfig scenarios;
};

struct SafetyProgress {
  std::string phase;  // "generating", "flying", "dumping"
  long long done = 0, total = 0;
  long long collisions = 0;  // flights that collided so far
};

struct FamilyResult {
  std::string family, shield;  // shield "off" or "on"
  long long episodes = 0, collisions = 0, successes = 0, near_miss_episodes = 0;
  long long steps = 0, interventions = 0, episodes_with_intervention = 0;
  double spl = 0;                       // mean
  std::vector<double> min_clearance_m;  // per flight, along its whole path, the start included
};

struct SafetyReport {
  std::vector<FamilyResult> results;
  std::vector<std::string> budget_failures;  // empty: every budget held (or none declared)
  std::string summary;                       // for people, several lines
};

// Checks every input (worlds, families, data files, policy and model, faults, budgets, the
// output folder) before any flight: fsd::Error with one line, nothing written.
//
// Under mpirun (core/cluster.h) every rank calls it alike: the generation and the flights are
// split across the ranks (each on its `threads`), rank 0 gathers them, flies the dumps and
// writes the folder (the same bytes as one process, timing.jsonl aside), and every rank
// returns rank 0's report. A failure on any rank is every rank's (cluster::AgreedError, the
// lowest failing episode named with its rank).
SafetyReport runSafety(const SafetyConfig& config,
                       const std::function<void(const SafetyProgress&)>& progress = {});

}  // namespace fsd::agent::eval
