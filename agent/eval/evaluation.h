// `fsdvln eval`: a policy flown over an episode file, the episodes in parallel, each worker thread
// with its own environment per world (its GL context made and used on that thread), results
// stored by episode index so that the output is the same bytes for any thread count. It is
// resumable: every finished episode is appended to a journal beside the output folder, and a run
// with the same arguments skips what the journal holds (a torn last line is dropped), ending with
// the bytes an uninterrupted run writes. The output folder is built out of sight and renamed into
// place at the end (core/staging.h, the one --force rule). Under `mpirun -n R` the episodes are
// flown in rounds across the ranks (core/cluster.h) and rank 0 alone journals and writes; with
// a shard (`--shard I/N`) only the episodes i % N == I are flown, into a shard folder that
// `eval merge` (agent/eval/merge.h) puts together with the others. Formats: docs/formats.md;
// how it works: docs/internals/eval.md.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "agent/runtime/dual_system.h"
#include "agent/runtime/environment.h"
#include "core/cluster.h"
#include "core/staging.h"
#include "sim/metrics.h"

namespace fsd::agent::eval {

inline constexpr const char* kSummarySchema = "fsdvln.eval/1";
inline constexpr const char* kJournalSchema = "fsdvln.eval_journal/1";
inline constexpr const char* kShardSchema = "fsdvln.eval_shard/1";
// What --force may replace: a folder whose summary.json has kSummarySchema and that holds only
// what an evaluation writes.
const FolderKind& evaluationKind();
// The same for a shard folder (summary.json of kShardSchema).
const FolderKind& evaluationShardKind();

struct EvalConfig {
  std::string data;    // the episode file (fsdvln.episode/1 lines), a data set split or any other
  std::string policy;  // a registered policy's name
  std::string model;   // a learned policy's model file; "" for none
  int threads = 2;     // worker threads; the output does not depend on it
  std::optional<long long> limit;  // the first N episodes; none: all
  std::uint64_t seed = 0;          // episode i flies with mixSeed(seed, i)
  bool blank_frames = false;       // BlankFramesPolicy around the policy
  int sample_steps = 0;            // fsd: DDIM passes per decision, 0 = the model's K
  sim::MetricConvention convention = sim::MetricConvention::Textbook;
  // Policy fsd flies through the dual-system runtime in this mode (its seed: each episode's,
  // its sample_steps and blank_frames: the fields above); none: lockstep. Any other policy
  // refuses a mode other than lockstep.
  std::optional<DualSystemConfig> dual;
  // The run dumps (agent/runtime/run_recorder.h: frames, depth, trajectory, top-down map,
  // montage, metrics) of the first N episodes, into OUT/dumps/NNNNN/ (the episode's index); a
  // resumed run flies those of its journaled episodes again for their dumps.
  long long dumps = 0;
  // Only the episodes i with i % shard.count == shard.index (of the first `limit`), into a shard
  // folder (summary.json of kShardSchema, episodes.jsonl, timing.jsonl, dumps/) for `eval
  // merge`; refused under mpirun with more than one rank (the ranks split the episodes already).
  std::optional<cluster::Shard> shard;
  std::string out;                // the output folder
  bool force = false;             // replace an earlier evaluation, or start an unfinished one over
  EnvironmentConfig environment;  // the simulator and the run camera (defaults)
  // Called once an episode's line is in the journal (on the worker thread that flew it; under
  // mpirun, at rank 0, on the calling thread for the other ranks' episodes); what it throws
  // ends the run as a failing episode would (the tests interrupt a run there, as a kill would).
  std::function<void(long long index)> after_journaled;
};

// A 95 % confidence interval (Wilson score) of a rate.
struct Interval {
  double low = 0, high = 0;
};
// The 97.5 % quantile of the standard normal: two-sided 95 %.
inline constexpr double kZ95 = 1.959963984540054;
// Wilson's score interval for `successes` of `n` (n > 0): centred on (p + z^2/2n) / (1 + z^2/n),
// half-width z / (1 + z^2/n) * sqrt(p(1 - p)/n + z^2/4n^2). Unlike p +- z sqrt(p(1 - p)/n) it
// stays in [0, 1] and is not empty at 0 or n successes.
Interval wilsonInterval(long long successes, long long n, double z = kZ95);

struct EvalProgress {
  long long done = 0, total = 0;
  long long resumed = 0;    // of done, taken from the journal of an earlier run
  long long successes = 0;  // of done
};

struct EvalReport {
  long long episodes = 0, resumed = 0;  // of a shard: its own
  // Under mpirun: rank 0's; the other ranks get the summary line alone.
  sim::AggregateMetrics aggregate;
  Interval success_interval;
  std::string summary;  // one line for people
};

// Checks everything (flags' values, the episode file, the policy, its model and the data set's
// vocabulary, the output folder and the journal) before any episode runs; throws fsd::Error
// with one line then and writes nothing. `progress` is called from the calling thread, about 4
// times a second and once at the end (under mpirun: at rank 0 only, with the job's progress).
//
// Under mpirun every rank calls it with the same config. The checks run on every rank and are
// agreed (cluster::agree: a failure anywhere fails every rank with the same
// cluster::AgreedError, "rank R of N: ..."); only rank 0 makes the output folder and the journal;
// a failing episode fails the job with "rank R of N: episode I (ID): ...".
EvalReport evaluate(const EvalConfig& config,
                    const std::function<void(const EvalProgress&)>& progress = {});

// The journal of an unfinished evaluation into `out`: a hidden file beside it
// (PARENT/.NAME.eval-journal.jsonl), so that it outlives a killed run.
std::string journalPath(const std::string& out);

}  // namespace fsd::agent::eval
