// `fsdvln train`: train a policy on a data set's train split (agent/train).
#include <CLI/CLI.hpp>
#include <chrono>
#include <exception>
#include <filesystem>
#include <memory>

#include "agent/train/trainer.h"
#include "core/cluster.h"
#include "core/error.h"
#include "core/text.h"
#include "tools/command.h"
#include "tools/parse_args.h"
#include "tools/progress.h"

namespace {

// One progress bar per phase (tools/progress.h): frames, stage 1, vlsf (episodes), stage 2,
// the stages' with the latest loss and the training throughput as the note.
class TrainProgress {
 public:
  void operator()(const fsd::agent::train::TrainStatus& s) {
    if (!bar_ || s.phase != phase_) {
      phase_ = s.phase;
      // A resumed stage starts part-way: the rate counts this run's steps only.
      first_ = s.done;
      const bool stage = phase_.rfind("stage", 0) == 0;
      bar_ = std::make_unique<fsd::tools::ProgressBar>(phase_, stage                ? "steps"
                                                               : phase_ == "frames" ? "frames"
                                                                                    : "ep");
    }
    const std::string note = s.phase.rfind("stage", 0) == 0
                                 ? "loss " + fsd::fixed(s.loss, 4) + "  " +
                                       fsd::fixed(s.samples_per_s, 0) + " samples/s "
                                 : "";
    bar_->update(s.done, s.total, first_, note);
  }

 private:
  std::string phase_;
  long long first_ = 0;
  std::unique_ptr<fsd::tools::ProgressBar> bar_;
};

void setupTrain(CLI::App& app) {
  struct Args {
    std::string data, out, preset = "default", config, model, init;
    bool resume = false, quiet = false;
    int threads = 2, stop_after = 0;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "train",
      "Train a policy on a data set's train split: stage 1 end to end, stage 2 the fast system "
      "on cached VL_sf (resumable)");
  cmd->add_option("--data", args->data, "data set folder (train.jsonl, vocab.json, worlds/)")
      ->required();
  cmd->add_option("--out", args->out, "run folder to create (loss.csv, checkpoint, model)")
      ->required();
  cmd->add_option("--model", args->model,
                  "the trainable policy: fsd (default), or a baseline (its preset; a --config "
                  "names its baseline in /baseline)")
      ->check(fsd::tools::oneOf(fsd::agent::train::trainerNames()));
  auto* p = cmd->add_option("--preset", args->preset, "tiny, default or long")
                ->check(fsd::tools::oneOf(fsd::agent::train::presetNames()))
                ->capture_default_str();
  cmd->add_option("--config", args->config, "training config file (fsdvln.train_config/1)")
      ->excludes(p);
  cmd->add_option("--init", args->init,
                  "start from this model file (its weights, sizes and normalisation) instead of "
                  "a fresh initialisation: a fine-tune");
  cmd->add_flag("--resume", args->resume, "continue the run in --out from its checkpoint");
  cmd->add_option("--threads", args->threads, "worker threads (frames and gradients)")
      ->check(fsd::tools::integerFrom(1, 256))
      ->capture_default_str();
  cmd->add_option("--stop-after", args->stop_after,
                  "stop after this many optimiser steps, checkpoint written (0 = never)")
      ->check(fsd::tools::integerFrom(0, 100000000));
  cmd->add_flag("--quiet", args->quiet, "no progress line");
  cmd->callback([args] {
    namespace train = fsd::agent::train;
    train::TrainConfig config;
    std::string policy;
    train::TrainData data;
    // Every rank reads the same inputs and fails alike: said once (cluster::agree); with one
    // process the error itself.
    std::exception_ptr failed;
    try {
      config = args->config.empty()
                   ? *train::preset(args->preset, args->model.empty() ? "fsd" : args->model)
                   : train::loadTrainConfig(args->config);
      policy = args->model.empty() ? config.policy() : args->model;
      if (policy != config.policy())
        throw fsd::Error(args->config + ": /baseline: the config of " + config.policy() +
                         ", not of --model " + policy);
      if (!args->init.empty()) {
        if (policy != "fsd")
          throw fsd::Error("--init: starts an fsd run from an fsd model; not for " + policy);
        config = train::withInit(std::move(config), args->init);
      }
      data = train::loadTrainData(
          args->data, config.episodes,
          config.baseline ? config.baseline->maxTextTokens() : config.model.slow.max_text_tokens);
    } catch (...) {
      failed = std::current_exception();
    }
    fsd::cluster::agree(failed);
    TrainProgress bar;
    train::TrainOptions o;
    o.run_dir = args->out;
    o.threads = args->threads;
    o.resume = args->resume;
    o.data_label = args->data;
    o.stop_after = args->stop_after;
    if (!args->quiet) o.progress = [&bar](const train::TrainStatus& s) { bar(s); };
    const auto start = std::chrono::steady_clock::now();
    const train::TrainOutcome r = train::requireTrainer(policy)(data, config, o);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::string where = std::filesystem::path(args->out) / "model.safetensors";
    std::string across;
    if (r.ranks > 1 && r.step_s > 0) {
      // What the network cost (docs/internals/train.md): per step, this rank's reduced bytes
      // and the time spent in the reduction's calls.
      across = ", " + std::to_string(r.ranks) + " ranks: " + fsd::fixed(r.reduced_bytes / 1e6, 2) +
               " MB reduced a step, " + fsd::fixed(r.reduce_s * 1e3, 2) + " of " +
               fsd::fixed(r.step_s * 1e3, 1) + " ms a step in the reduction";
    }
    fsd::tools::printLine(r.finished
                              ? where + ": " + std::to_string(r.steps) + " steps, final loss " +
                                    fsd::fixed(r.final_loss, 4) + ", " + fsd::fixed(secs / 60, 1) +
                                    " min" + across
                              : args->out + ": stopped after step " + std::to_string(r.steps) +
                                    " (checkpoint written; --resume continues)" + across);
  });
}

}  // namespace

FSDVLN_COMMAND("", 50, setupTrain);
