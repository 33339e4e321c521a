// Training the learned baselines (docs/internals/baselines.md) on the data fsd trains on, with
// its care: the same train split, frames rendered once (frames.h), word dropout, AdamW with
// warm-up + cosine and clipping, gradients summed in group order over worker replicas (the same
// bytes with any thread count), checkpoints with the optimiser's moments and loss.csv — one
// stage, `stage1` of the config:
//   reactive  batches of `episodes` episodes x `samples` waypoints drawn as fsd's are (stops and
//             turns weighted up), cross-entropy of the next primitive;
//   seq2seq, cma  batches of `episodes` whole episodes, teacher-forced, cross-entropy of every
//             step's primitive weighted by stop_weight / turn_weight (the same emphasis);
//   random    no optimisation: its stop probability is the train split's stops per action.
// Registered as trainers "random", "reactive", "seq2seq" and "cma".
#pragma once

#include <optional>

#include "agent/baselines/baseline_model.h"
#include "agent/train/trainer.h"

namespace fsd::agent::train {

struct BaselineTrainResult {
  std::optional<baselines::BaselineModel> model;  // when finished
  int steps = 0;
  double final_loss = 0;
  bool finished = false;
  int ranks = 1;  // the figures of TrainResult (trainer.h)
  double step_s = 0, reduce_s = 0, reduced_bytes = 0;
};

// config.baseline must be set. The run folder as trainModel's: train_config.json, loss.csv,
// checkpoint.safetensors while training, model.safetensors (fsdvln.baseline_model/1) at the end.
BaselineTrainResult trainBaseline(const TrainData& data, const TrainConfig& config,
                                  const TrainOptions& options);

// Registers the four trainers (trainer.cpp calls it once, so that a static archive keeps them).
bool registerBaselineTrainers();

}  // namespace fsd::agent::train
