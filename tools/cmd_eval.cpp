// `fsdvln eval`: a policy flown over an episode file into an evaluation folder (episodes.jsonl,
// summary.json, summary.md, timing.jsonl); resumable; across the ranks of mpirun, or one shard
// of the episodes (--shard I/N) for `fsdvln eval merge` (tools/cmd_eval_merge.cpp, a
// subcommand of this one). The work is agent/eval's.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdint>
#include <optional>

#include "agent/eval/evaluation.h"
#include "agent/runtime/policy.h"
#include "core/cluster.h"
#include "core/text.h"
#include "tools/command.h"
#include "tools/dual_flags.h"
#include "tools/parse_args.h"
#include "tools/progress.h"

namespace {

void setupEval(CLI::App& parent) {
  struct Args {
    fsd::agent::eval::EvalConfig config;
    std::string metrics = "textbook";
    std::optional<long long> limit;
    std::string shard;
    bool quiet = false;
    fsd::tools::DualFlags dual;
  };
  auto args = std::make_shared<Args>();
  fsd::agent::eval::EvalConfig& c = args->config;
  CLI::App* cmd = parent.add_subcommand(
      "eval",
      "Fly a policy over an episode file, episodes in parallel and resumable: episodes.jsonl, "
      "summary.json (fsdvln.eval/1), summary.md, timing.jsonl; under mpirun -n R across the "
      "ranks; `eval merge` puts the folders of --shard I/N together");
  // `eval merge DIR... --out OUT` or no subcommand at all (the evaluation itself). The flags
  // the evaluation requires are checked in the callback, so that merge goes without them.
  cmd->require_subcommand(0, 1);
  cmd->add_option("--data", c.data,
                  "(required) episode file (fsdvln.episode/1 lines), e.g. DIR/val_seen.jsonl");
  cmd->add_option(
      "--policy", c.policy,
      "(required) a registered policy: fsd, oracle, blind, random, seq2seq, cma, reactive, ...");
  cmd->add_option("--model", c.model,
                  "the policy's model file (fsd, blind and the baselines need one)");
  cmd->add_option("--threads", c.threads, "worker threads (the result does not depend on it)")
      ->capture_default_str()
      ->check(fsd::tools::integerFrom(1, 64));
  cmd->add_option("--limit", args->limit, "only the first N episodes")
      ->check(fsd::tools::integerFrom(1, 1000000000));
  cmd->add_option("--sample-steps", c.sample_steps,
                  "fsd: DDIM passes per decision (0 = the model's K)")
      ->check(fsd::tools::integerFrom(0, 100));
  cmd->add_option("--seed", c.seed, "episode i flies with the seed mixSeed(S, i)")
      ->capture_default_str();
  cmd->add_flag("--blank-frames", c.blank_frames,
                "replace every frame by a mid-grey (128) image of its size: language alone");
  cmd->add_option("--metrics", args->metrics,
                  "metrics convention: textbook, aerialvln, openfly, citynav, traveluav")
      ->capture_default_str();
  cmd->add_option("--out", c.out,
                  "(required) the evaluation folder (refused if it holds a finished one, see "
                  "--force)");
  cmd->add_flag("--force", c.force,
                "replace an earlier evaluation in --out, and start an unfinished one over");
  cmd->add_flag("--quiet", args->quiet, "no progress bar");
  cmd->add_option("--dumps", c.dumps,
                  "also the run dumps (frames, depth, trajectory, map, montage) of the first N "
                  "episodes, in OUT/dumps/NNNNN/")
      ->check(fsd::tools::integerFrom(0, 100000000));
  cmd->add_option("--shard", args->shard,
                  "I/N: only the episodes i with i % N == I (0 <= I < N), into a shard folder for "
                  "`fsdvln eval merge` (array jobs without MPI; not under mpirun)");
  fsd::tools::addDualFlags(cmd, args->dual, "lockstep");
  cmd->callback([args, cmd] {
    if (cmd->got_subcommand("merge")) return;  // merge's own callback did the work
    for (const char* flag : {"--data", "--policy", "--out"}) {
      if (cmd->get_option(flag)->count() == 0) throw CLI::RequiredError(flag);
    }
    fsd::agent::eval::EvalConfig config = args->config;
    if (cmd->get_option("--shard")->count() > 0) {
      try {
        config.shard = fsd::cluster::parseShard(args->shard);
      } catch (const fsd::Error& e) {
        throw fsd::tools::FlagError(e.what());
      }
      if (fsd::cluster::distributed()) {
        throw fsd::tools::FlagError(
            "--shard: a shard runs as one process, and under mpirun the " +
            std::to_string(fsd::cluster::size()) +
            " ranks split the episodes already: use --shard or mpirun, not both");
      }
    }
    config.dual = fsd::tools::dualConfig(args->dual);
    config.limit = args->limit;
    config.convention = fsd::tools::asFlagError(
        "--metrics", [&] { return fsd::sim::requireConvention(args->metrics); });
    const std::vector<std::string> names = fsd::agent::policyNames();
    if (std::find(names.begin(), names.end(), config.policy) == names.end()) {
      // makePolicy's own message, named by the flag.
      fsd::tools::asFlagError("--policy", [&] { return fsd::agent::makePolicy(config.policy); });
    }
    fsd::tools::ProgressBar bar("eval");
    std::function<void(const fsd::agent::eval::EvalProgress&)> progress;
    if (!args->quiet) {
      progress = [&bar](const fsd::agent::eval::EvalProgress& p) {
        // Fixed width, so that a shorter figure never leaves a digit of the last one behind.
        const std::string sr =
            p.done > 0 ? fsd::format("SR %5.1f %%", 100.0 * double(p.successes) / double(p.done))
                       : "SR   -  ";
        bar.update(p.done, p.total, p.resumed, sr);
      };
    }
    const auto report = fsd::agent::eval::evaluate(config, progress);
    fsd::tools::printLine(fsd::printable("eval: " + report.summary));
  });
}

}  // namespace

FSDVLN_COMMAND("", 45, setupEval);
