// `fsdvln eval merge`: the shard folders of `fsdvln eval --shard I/N` (array jobs without MPI)
// put together into the evaluation folder that one run over every episode writes, byte for
// byte (timing.jsonl holds the shards' own measured times). The shards are checked to belong to
// one evaluation, and to cover every episode exactly once, before anything is written. Formats:
// docs/formats.md (shard folder); how it works: docs/internals/eval.md.
#pragma once

#include <string>
#include <vector>

#include "agent/eval/evaluation.h"

namespace fsd::agent::eval {

struct MergeConfig {
  std::vector<std::string> shards;  // the shard folders, in any order, each shard once
  std::string out;                  // the evaluation folder to write
  bool force = false;               // replace an earlier evaluation in `out` (the one rule)
};

// Throws fsd::Error with one line, writing nothing, when a folder is not a shard, when the
// shards differ in anything that changes a result or the summary (data, model, policy, mode,
// convention, seed, blank frames, sample steps, episodes, dumps, shard count), when a shard is
// missing or given twice, or when a shard's files do not hold exactly its episodes.
EvalReport mergeShards(const MergeConfig& config);

}  // namespace fsd::agent::eval
