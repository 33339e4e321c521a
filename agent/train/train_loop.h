// The pieces every trainer's loop shares (fsd's two-stage trainer, trainer.h, and the
// baselines', baseline_trainer.h): parameter copies between the master network and the worker
// replicas, gradients summed in group order, the checkpoint file and loss.csv. Internal to
// agent/train.
#pragma once

#include <chrono>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "agent/fast/actions.h"
#include "agent/nn/optim.h"
#include "agent/nn/param.h"
#include "agent/nn/safetensors.h"

namespace fsd::agent::train {

inline constexpr const char* kCheckpointSchema = "fsdvln.train_checkpoint/1";
using Clock = std::chrono::steady_clock;

void copyValues(const nn::ParamList<float>& from, const nn::ParamList<float>& to);
// Every parameter's gradient into one flat vector, and back (added; frozen ones skipped).
void gradsTo(const nn::ParamList<float>& list, std::vector<float>& out);
void addGrads(const std::vector<float>& g, const nn::ParamList<float>& list);

struct Checkpoint {
  int stage = 1;  // the stage to run next
  int step = 0;   // that stage's next step
  int adamSteps = 0;
  fast::Normalization normalization;
};

std::string join(const std::string& dir, const char* name);
// A fresh run refuses an existing folder; a resumed one needs its train_config.json, equal to
// `configText`, and no model.safetensors yet. fsd::Error otherwise.
void checkRunFolder(const std::string& run, const std::string& configText, bool resume);
void createRunFolder(const std::string& run, const std::string& configText);
// Weights ("param." names), the AdamW moments when `adam` is given, stage, step and the config.
void saveCheckpoint(const std::string& path, const Checkpoint& c,
                    const nn::ParamList<float>& params, const nn::AdamW<float>* adam,
                    const std::string& configText);
int metaInt(const nn::SafetensorsData& d, const std::string& key, const std::string& file);
// Loads values (and the moments, when `adam` is given) by name; every one must be there.
void loadTensors(const nn::SafetensorsData& d, const std::string& file,
                 const nn::ParamList<float>& params, nn::AdamW<float>* adam);

// loss.csv: one row per logged step; resuming keeps the rows up to the checkpoint.
class LossLog {
 public:
  LossLog(const std::string& path, bool resume, int stage, int step);
  void row(int stage, int step, double loss, double lr, double gnorm, double rate);

 private:
  std::string path_;
  std::ofstream out_;
};

// Runs fn(group, worker) for every group on the pool (core/parallel.h); `worker` names the
// replica a group's passes run on, and the results go by group, so the thread count and the
// order the groups are handed out change nothing.
void forGroups(int groups, int threads, const std::function<void(int, int)>& fn);

// ------------------------------------------------------------------------- across the ranks
// Data-parallel training under `mpirun -n R` (core/cluster.h; docs/internals/train.md). With one
// process every function here is the single-process code path, byte for byte.

// The episode groups [begin, end) of a batch of `groups` that this rank computes: rank r of R
// the r-th contiguous R-th (all of them with one process).
struct GroupRange {
  int begin = 0, end = 0;
  int count() const { return end - begin; }
};
GroupRange groupShare(int groups);
// A stage whose batch of `groups` episode groups does not divide by the rank count:
// cluster::AgreedError (every rank sees the same config and rank count) naming `pointer`
// ("train config: /stage1/episodes: expected a multiple of the 3 ranks of mpirun -n 3, got 16
// episode groups a batch").
void checkBatchSplits(int groups, const std::string& pointer);

// The batch's gradient, summed into the master's grads (zeroed first): the groups' flat
// gradients (gradsTo of a replica's list, laid out as `params`) in group order, frozen ones
// skipped. With R ranks each rank sums its groups, then the trainable floats of those sums are
// added across the ranks (MPI_Iallreduce in chunks, each started as soon as its local sum is
// done); `whileReducing` runs after the last chunk was started and before any is waited for,
// so that work which does not need the gradient overlaps the network. Every rank ends with the
// same sum. One process: zeroGrad and addGrads in group order, exactly.
class GradientSum {
 public:
  explicit GradientSum(const nn::ParamList<float>& params);
  // `scalars` (the loss terms) are summed across the ranks too, in double.
  void sum(const std::vector<std::vector<float>>& groupGrads, GroupRange range, double* scalars,
           std::size_t scalarCount, const std::function<void()>& whileReducing);
  long long trainableFloats() const { return trainable_; }
  // Wall time spent in the reduction's calls (starting, waiting): what the network cost the
  // step beyond what overlapped; 0 with one process.
  double reduceSeconds() const { return reduceSeconds_; }

 private:
  struct Segment {
    std::size_t param, flat, packed, size;
  };
  nn::ParamList<float> params_;
  std::vector<Segment> segments_;
  long long trainable_ = 0;
  std::vector<float> packed_;
  double reduceSeconds_ = 0;
};

// Every rank ends with every item of [0, n): item i is made by rank i % R (cluster::shareOf)
// and its `bytes(i)` bytes at `data(i)` (allocated by the caller on every rank) go to every
// other rank, through rank 0, in blocks of about 64 MB (gather, then broadcast). A collective;
// nothing with one process.
void shareItems(long long n, const std::function<std::size_t(long long)>& bytes,
                const std::function<char*(long long)>& data);

// After a checkpoint: every rank's copy of `params` must be the same bytes (MPI_Allreduce
// gives every rank the same sum, and every rank then takes the same optimiser step). A rank
// whose weights differ is an internal error that every rank reports (cluster::agree). A
// collective; nothing with one process.
void checkSameWeights(const nn::ParamList<float>& params, const std::string& where);

// Reads a run's checkpoint at rank 0 (the output folder needs to be visible there only) and
// gives every rank its contents; nullopt when there is none. Callers pass `read` = whether the
// run resumes. A collective.
std::optional<nn::SafetensorsData> readCheckpointEverywhere(const std::string& path, bool read);

// Runs `fn` on rank 0 only (the run folder's checks and writes); its failure becomes every
// rank's (cluster::agree; with one process the exception itself). A collective.
void onRoot(const std::function<void()>& fn);
// Runs `fn` on every rank; a failure on any becomes every rank's (as above).
void onEveryRank(const std::function<void()>& fn);

}  // namespace fsd::agent::train
