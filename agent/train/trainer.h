// The two-stage trainer (paper Sec. 3.3, DESIGN.md "Training"):
//   stage 1  slow and fast systems end to end from scratch (we have no pretrained
//            vision-language model), on frames rendered once (frames.h);
//   stage 2  the slow system frozen, VL_sf computed once per waypoint and cached, the fast
//            system fine-tuned — every weight, or LoRA adapters (alpha 16) on the DiT.
// The loss is TW-MSE (or plain MSE) on the predicted clean chunk of the diffusion model,
// AdamW with warm-up + cosine and gradient clipping; a batch is split by episode over worker
// threads, each with its own replica of the network, and the per-episode gradients are summed
// in episode order, so the weights are the same bytes with any thread count. Under
// `mpirun -n R` each rank takes its share of every batch's groups and the gradients are summed
// across the ranks before the step every rank takes alike (train_loop.h); rank 0 alone writes
// the run folder. The loss curve is then the single process's to float rounding.
//
// The run folder: train_config.json, loss.csv, checkpoint.safetensors (atomic, with the
// optimiser's moments; the random draws are a function of seed and step), model.safetensors
// at the end, with the provenance in its metadata. A run killed at any point and resumed
// reaches the same final weights, bit for bit.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "agent/model/fsd_model.h"
#include "agent/train/samples.h"
#include "agent/train/train_config.h"

namespace fsd::agent::train {

struct TrainStatus {
  std::string phase;  // "frames", "stage 1", "vlsf", "stage 2"
  long long done = 0, total = 0;
  double loss = 0;  // the latest logged loss (stages)
  double samples_per_s = 0;
};

struct TrainOptions {
  std::string run_dir;
  int threads = 2;
  bool resume = false;
  // Where the data came from, for the provenance ("" in memory).
  std::string data_label;
  std::function<void(const TrainStatus&)> progress;
  // Stops after this many optimiser steps of the whole run (tests of resume; 0 = never), as
  // if killed right after the checkpoint of that step.
  int stop_after = 0;
};

struct TrainResult {
  model::FsdModel model;
  int steps = 0;          // optimiser steps of both stages
  double final_loss = 0;  // the mean loss of the last logged interval
  bool finished = false;  // false when stop_after cut the run short
  // Across the ranks of mpirun (1 rank: a plain run): the trainable floats each stage's
  // gradient holds (its reduction sends 4 bytes each), and per optimiser step of this run the
  // wall time, the part of it spent in the reduction's calls (what did not overlap) and the
  // bytes this rank reduced (cluster::bytesReduced; 0 with one rank).
  int ranks = 1;
  long long stage1_floats = 0, stage2_floats = 0;
  double step_s = 0, reduce_s = 0, reduced_bytes = 0;
};

// Trains on `data`, writing the run folder. A fresh run refuses an existing folder; a resumed
// run needs the folder's train_config.json, which must equal `config`. Errors are fsd::Error.
TrainResult trainModel(const TrainData& data, const TrainConfig& config,
                       const TrainOptions& options);

// `config` made to start from the model file `path` (`fsdvln train --init`): its `init` set and
// its /model replaced by that model's config. fsd::Error naming the file for a bad model.
TrainConfig withInit(TrainConfig config, const std::string& path);

// What `fsdvln train` reports of any trainer's run.
struct TrainOutcome {
  int steps = 0;
  double final_loss = 0;
  bool finished = false;
  int ranks = 1;  // the figures of TrainResult
  double step_s = 0, reduce_s = 0, reduced_bytes = 0;
};

// Trainable policies by name, as the runtime registers policies: `fsdvln train --model NAME`
// runs the one registered under NAME ("fsd": trainModel; the baselines: baseline_trainer.h),
// with a config whose policy() is NAME. A second registration of a name throws fsd::Error;
// registerTrainer returns true for a static initialiser.
using TrainerFn =
    std::function<TrainOutcome(const TrainData&, const TrainConfig&, const TrainOptions&)>;
bool registerTrainer(const std::string& name, TrainerFn trainer);
// The trainer called `name`; throws fsd::Error listing the registered ones for another name.
const TrainerFn& requireTrainer(const std::string& name);
std::vector<std::string> trainerNames();  // sorted

}  // namespace fsd::agent::train
