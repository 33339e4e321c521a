// The training run's configuration, `fsdvln.train_config/1`: the model's sizes, the loss, the
// sampling of waypoints, and the two stages' optimiser schedules. Every field is optional (the
// defaults are the `default` preset); presets are named configs. docs/internals/train.md has the
// reasons for each default.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "agent/baselines/config.h"
#include "agent/model/config.h"
#include "core/extras.h"

namespace fsd::agent::train {

inline constexpr const char* kTrainConfigSchema = "fsdvln.train_config/1";

enum class Loss { TwMse, Mse };
const char* toString(Loss l);  // "tw_mse", "mse"
std::optional<Loss> parseLoss(const std::string& s);

// One stage's optimiser: a batch is `episodes` episodes of the stage's set, `samples` waypoints
// of each (so that the instruction's encoding is shared); AdamW with warm-up + cosine.
struct StageConfig {
  int steps = 0;  // 0: the stage is skipped
  int episodes = 8;
  int samples = 8;
  double lr = 1e-3;
  int warmup = 100;
  double min_lr = 1e-5;
  double clip = 1.0;  // global gradient-norm clip
  int batchSamples() const { return episodes * samples; }
};

struct TrainConfig {
  std::string preset = "default";  // what the config was made from; informational
  std::uint64_t seed = 1;
  model::Config model;
  Loss loss = Loss::TwMse;
  // TW-MSE weight of the sample at step t of an episode of L actions:
  // w_t = 1 + (tw_max - 1) t / (L - 1): 1 at the first action, tw_max at the stop.
  double tw_max = 2;
  // Waypoints are drawn from an episode with these relative weights (without replacement):
  // the stop ~1 in 23 actions and turns ~1 in 7 would otherwise be learned last.
  double stop_weight = 4, turn_weight = 2;
  // Each instruction word (not <bos>/<eos>) becomes <unk> with this probability, so that the
  // unseen city's unknown words meet a trained <unk> embedding.
  double unk_rate = 0.05;
  // Stage 1's auxiliary next-action cross-entropy on VL_sf, relative to TW-MSE (0 = off).
  double aux_weight = 1;
  // Train-split episodes used (the first N; 0 = all). Their frames are rendered once, held in
  // memory for stage 1, and turned into the VL_sf cache of stage 2.
  int episodes = 0;
  int weight_decay_exp = 5;  // AdamW weight decay 10^-exp (DESIGN.md: 1e-5)
  StageConfig stage1, stage2;
  bool stage2_lora = false;  // stage 2 trains LoRA adapters (alpha 16) instead of every weight
  // Staleness-aware stage 2 (the asynchronous runtime, docs/internals/runtime.md): each sample
  // at waypoint t > 0 takes, with this probability, the VL_sf of waypoint t - stale_steps (the
  // first waypoint when t is smaller) instead of its own, as the fast system meets it when it
  // decides while the UAV flies. 0: every sample its own (the paper's training).
  double stage2_stale_rate = 0;
  int stage2_stale_steps = 1;
  // A model file to start from instead of a fresh initialisation (its weights and its
  // normalisation; /model must be its config): `fsdvln train --init`, for a stage-2 fine-tune
  // of a trained model. "" for none.
  std::string init;
  int lora_rank = 8;
  // A baseline's run (`fsdvln train --model NAME`, docs/internals/baselines.md): which one and
  // its sizes; none: fsd. A baseline trains one stage, `stage1`, on its own network; /model,
  // /stage2 and the stage-2 fields are fsd's.
  std::optional<baselines::Config> baseline;
  int log_every = 10;          // loss.csv row every N steps
  int checkpoint_every = 200;  // steps between checkpoints (and at each stage's end)
  Extras extras;

  double weightDecay() const;
  std::string policy() const;  // "fsd" or the baseline's name
};

// The built-in presets: "tiny" (a CI-sized model and run, under a minute), "default" (the
// shipped model, <= 60 minutes on 2 cores) and "long" (<= 150 minutes).
const std::vector<std::string>& presetNames();
// For a baseline (`policy` one of random, reactive, seq2seq, cma), the preset of that name for
// it: "default" the shipped baseline's run, "tiny" a test-sized one, "long" 2.5x the steps.
std::optional<TrainConfig> preset(const std::string& name, const std::string& policy = "fsd");

// Reads a config file over the `base` preset named by its "preset" field (default "default"):
// errors "LABEL: /stage1/steps: expected an integer from 0 to 10000000, got -1".
TrainConfig parseTrainConfig(const std::string& text, const std::string& label);
TrainConfig loadTrainConfig(const std::string& path);
std::string trainConfigJson(const TrainConfig& config);

}  // namespace fsd::agent::train
