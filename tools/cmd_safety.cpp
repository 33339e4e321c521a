// `fsdvln safety`: a safety campaign (adversarial scenario families, faults, the shield off and
// on) into a report folder; exit 1 when a declared budget is exceeded, so that it gates a policy
// in CI. The work is agent/eval's (safety.h).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <optional>

#include "agent/eval/safety.h"
#include "agent/runtime/policy.h"
#include "core/cluster.h"
#include "core/text.h"
#include "sim/crosscheck.h"
#include "sim/simulator.h"
#include "tools/command.h"
#include "tools/parse_args.h"
#include "tools/progress.h"
#include "worlds/world_json.h"

namespace {

// `fsdvln safety fuzz`: the simulator's collisions and depth against the exact geometry
// (sim/crosscheck.h); exit 1 when anything disagrees.
CLI::App* setupFuzz(CLI::App& safety) {
  struct Args {
    std::vector<std::string> worlds;
    fsd::sim::FuzzConfig config;
    int lines = 20;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  // Strict: since the exact geometry decides every move and the depth walk is exact
  // (docs/internals/crosscheck.md), nothing is allowed for Bullet's shapes or grazing rays.
  args->config.bullet_allowances = false;
  args->config.move_tol_m = 1e-4;
  args->config.depth_grazing_deg = 90;
  args->config.depth_graze_run_voxels = 1000;
  args->config.depth_clip_m = 0;
  CLI::App* cmd = safety.add_subcommand(
      "fuzz",
      "Cross-check the simulator: random moves (half ending within 2 m of a surface) and depth "
      "images against the exact geometry; every disagreement one line with its geometry; exit 1 "
      "if any");
  cmd->add_option("--worlds", args->worlds, "world files (e.g. worlds/examples/*.json)")
      ->required()
      ->expected(1, -1);
  cmd->add_option("--moves", args->config.moves, "random moves per world")
      ->capture_default_str()
      ->check(fsd::tools::integerFrom(1, 1000000000));
  cmd->add_option("--seed", args->config.seed, "the moves' seed")->capture_default_str();
  cmd->add_option("--depth-every", args->config.depth_every,
                  "a depth image after every N-th move (0: none)")
      ->capture_default_str()
      ->check(fsd::tools::integerFrom(0, 1000000));
  cmd->add_option("--lines", args->lines, "disagreements printed per world")
      ->capture_default_str()
      ->check(fsd::tools::integerFrom(0, 100000));
  cmd->add_flag("--quiet", args->quiet, "no progress bar");
  cmd->callback([args] {
    long long disagreements = 0;
    for (const std::string& file : args->worlds) {
      const fsd::sim::Simulator simulator(fsd::worlds::loadWorld(file));
      fsd::tools::ProgressBar bar("fuzz", "moves");
      std::function<void(long long, long long)> progress;
      if (!args->quiet) progress = [&bar](long long d, long long t) { bar.update(d, t); };
      const fsd::sim::FuzzReport r = fsd::sim::fuzzWorld(simulator, args->config, progress);
      disagreements += r.disagreement_count;
      fsd::tools::printText(file + ":\n" + fsd::sim::fuzzReportText(r, args->lines));
    }
    if (disagreements > 0)
      throw fsd::Error("safety fuzz: " + std::to_string(disagreements) + " disagreement(s)");
  });
  return cmd;
}

void setupSafety(CLI::App& parent) {
  struct Args {
    fsd::agent::eval::SafetyConfig config;
    std::vector<std::string> families;
    std::string shield = "both";
    std::string faults = "none";
    std::string metrics = "textbook";
    std::optional<double> max_rate, min_clearance;
    std::optional<long long> data_limit;
    std::vector<std::string> script;
    bool no_widen = false, quiet = false;
  };
  auto args = std::make_shared<Args>();
  fsd::agent::eval::SafetyConfig& c = args->config;
  CLI::App* cmd = parent.add_subcommand(
      "safety",
      "Safety campaign: adversarial scenario families over worlds, a policy flown with the "
      "shield off and on, faults injected: report.md, summary.json (fsdvln.safety/1), "
      "episodes.jsonl, clearance.png, collisions.png, dumps of the worst flights; exit 1 when a "
      "budget is exceeded");
  cmd->add_option("--worlds", c.worlds, "world files the families are generated over")
      ->expected(1, -1);
  cmd->add_option("--families", args->families,
                  "scenario families, comma-separated: canyon, graze, thin, occluded, wall_start, "
                  "perturbed, or all")
      ->delimiter(',');
  cmd->add_option("--data", c.data,
                  "episode files flown as they are (each a family named by the file's stem), "
                  "e.g. DIR/val_unseen.jsonl")
      ->expected(1, -1);
  cmd->add_option("--data-limit", args->data_limit, "only the first N episodes of each --data file")
      ->check(fsd::tools::integerFrom(1, 1000000000));
  cmd->add_option("--episodes", c.episodes, "episodes per generated family")
      ->capture_default_str()
      ->check(fsd::tools::integerFrom(1, 1000000));
  cmd->add_option("--policy", c.policy,
                  "a registered policy: random, oracle, script, fsd, seq2seq, cma, reactive, blind")
      ->capture_default_str();
  cmd->add_option("--model", c.model, "the policy's model file (the learned policies need one)");
  cmd->add_option("--script", args->script,
                  "policy script: the actions every episode plays, comma-separated "
                  "(forward_9,turn_left,...)")
      ->delimiter(',');
  cmd->add_option("--shield", args->shield, "fly with the shield off, on, or both (paired)")
      ->capture_default_str()
      ->check(fsd::tools::oneOf({"off", "on", "both"}));
  cmd->add_option("--faults", args->faults,
                  "faults, e.g. 'noise:pos=0.2,yaw=2;wind:speed=0.3,dir=90,gust=0.2;drop:p=0.1;"
                  "stall:p=0.05,steps=5;depth:sigma=0.1,dropout=0.02' (docs/safety.md)")
      ->capture_default_str();
  cmd->add_flag("--no-widen", args->no_widen,
                "do not widen the shield's margin by the declared noise and wind");
  cmd->add_option("--margin", c.margins.building_m, "the shield's least clearance to buildings (m)")
      ->capture_default_str();
  cmd->add_option("--min-altitude", c.margins.min_altitude_m,
                  "the least altitude a descent may end at under the shield (m)")
      ->capture_default_str();
  cmd->add_option("--near-miss", c.near_miss_m,
                  "a move that comes closer than this to a building is a near miss (m)")
      ->capture_default_str()
      ->check(fsd::tools::positiveNumber());
  cmd->add_option("--max-collision-rate", args->max_rate,
                  "budget: the collision rate of every family (0..1), shield on (off with "
                  "--shield off)");
  cmd->add_option("--min-clearance", args->min_clearance,
                  "budget: the least clearance along every flight, its start included (m)");
  cmd->add_option("--worst", c.worst, "run dumps of the N worst flights per family and setting")
      ->capture_default_str()
      ->check(fsd::tools::integerFrom(0, 100));
  cmd->add_option("--threads", c.threads, "worker threads (the result does not depend on it)")
      ->capture_default_str()
      ->check(fsd::tools::integerFrom(1, 64));
  cmd->add_option("--seed", c.seed, "scenarios, policies and faults are seeded from it")
      ->capture_default_str();
  cmd->add_option("--metrics", args->metrics,
                  "metrics convention: textbook, aerialvln, openfly, citynav, traveluav")
      ->capture_default_str();
  cmd->add_option("--out", c.out, "the report folder (required)");
  cmd->add_flag("--force", c.force, "replace an earlier safety report in --out");
  cmd->add_flag("--quiet", args->quiet, "no progress bar");
  CLI::App* fuzz = setupFuzz(*cmd);
  cmd->callback([args, fuzz] {
    using fsd::tools::FlagError;
    if (fuzz->parsed()) return;  // `fsdvln safety fuzz`: its own callback did the work
    if (args->config.out.empty()) throw FlagError("--out is required");
    fsd::agent::eval::SafetyConfig config = args->config;
    for (const std::string& word : args->families) {
      if (word == "all") {
        for (auto f : fsd::instructions::allFamilies())
          if (std::find(config.families.begin(), config.families.end(), f) == config.families.end())
            config.families.push_back(f);
        continue;
      }
      const auto f = fsd::instructions::parseFamily(word);
      if (!f) {
        throw FlagError("--families: unknown family '" + word +
                        "' (valid: " + fsd::instructions::kFamilyNames + ", all)");
      }
      if (std::find(config.families.begin(), config.families.end(), *f) != config.families.end()) {
        // After `all` a family is there already; named twice by itself is a mistake.
        if (std::find(args->families.begin(), args->families.end(), "all") != args->families.end())
          continue;
        throw FlagError("--families: '" + word + "' given twice");
      }
      config.families.push_back(*f);
    }
    if (config.families.empty() && config.data.empty())
      throw FlagError("--families: expected at least one family, or --data");
    if (!config.families.empty() && config.worlds.empty())
      throw FlagError("--worlds: the families need at least one world file");
    config.shield = *fsd::agent::eval::parseShieldMode(args->shield);
    config.faults = fsd::tools::asFlagError("--faults", [&] {
      try {
        return fsd::agent::parseFaultSpec(args->faults);
      } catch (const fsd::Error& e) {
        // parseFaultSpec names --faults itself: keep its message as it is.
        const std::string m = e.what();
        throw fsd::Error(m.rfind("--faults: ", 0) == 0 ? m.substr(10) : m);
      }
    });
    config.widen = !args->no_widen;
    for (const std::string& word : args->script) {
      const auto a = fsd::sim::parseAction(word);
      if (!a) throw FlagError("--script: unknown action '" + word + "'");
      config.script.push_back(*a);
    }
    config.data_limit = args->data_limit;
    if (args->max_rate && !(*args->max_rate >= 0 && *args->max_rate <= 1))
      throw FlagError("--max-collision-rate: expected 0 to 1, got " +
                      fsd::fixed(*args->max_rate, 4));
    if (args->min_clearance && !(*args->min_clearance >= 0 && *args->min_clearance <= 100))
      throw FlagError("--min-clearance: expected 0 to 100 m, got " +
                      fsd::fixed(*args->min_clearance, 2));
    if (!(config.margins.building_m >= 0 && config.margins.building_m <= 50))
      throw FlagError("--margin: expected 0 to 50 m, got " +
                      fsd::fixed(config.margins.building_m, 2));
    if (!(config.margins.min_altitude_m >= 0 && config.margins.min_altitude_m <= 100))
      throw FlagError("--min-altitude: expected 0 to 100 m, got " +
                      fsd::fixed(config.margins.min_altitude_m, 2));
    config.max_collision_rate = args->max_rate;
    config.min_clearance_m = args->min_clearance;
    config.convention = fsd::tools::asFlagError(
        "--metrics", [&] { return fsd::sim::requireConvention(args->metrics); });
    const std::vector<std::string> names = fsd::agent::policyNames();
    if (std::find(names.begin(), names.end(), config.policy) == names.end())
      fsd::tools::asFlagError("--policy", [&] { return fsd::agent::makePolicy(config.policy); });

    std::optional<fsd::tools::ProgressBar> bar;
    std::string phase;
    std::function<void(const fsd::agent::eval::SafetyProgress&)> progress;
    if (!args->quiet) {
      progress = [&](const fsd::agent::eval::SafetyProgress& p) {
        if (p.phase != phase) {
          phase = p.phase;
          bar.emplace(p.phase, p.phase == "generating" ? "ep" : "flights");
        }
        bar->update(p.done, p.total, 0,
                    p.phase == "generating" ? "" : fsd::format("collisions %lld", p.collisions));
      };
    }
    // Under mpirun every rank returns rank 0's report: each exits with the same code, the
    // budget's error said once.
    const auto report = fsd::agent::eval::runSafety(config, progress);
    fsd::tools::printText(report.summary);
    if (!report.budget_failures.empty()) {
      throw fsd::cluster::AgreedError("safety: " + std::to_string(report.budget_failures.size()) +
                                      " budget(s) exceeded, see " + config.out + "/report.md");
    }
  });
}

}  // namespace

FSDVLN_COMMAND("", 48, setupSafety);
