// The pieces every trainer's loop shares (fsd's two-stage trainer, trainer.h, and the
// baselines', baseline_trainer.h): parameter copies between the master network and the worker
// replicas, gradients summed in group order, the checkpoint file and loss.csv. Internal to
// agent/train.
#pragma once

#include <chrono>
#include <fstream>
#include <functional>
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

}  // namespace fsd::agent::train
