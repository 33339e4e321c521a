// `fsdvln model init|info`: make an untrained agent model for a data set's vocabulary, and
// summarise a model file.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>

#include "agent/baselines/baseline_info.h"
#include "agent/model/fsd_model.h"
#include "agent/model/model_info.h"
#include "agent/nn/safetensors.h"
#include "agent/train/accuracy.h"
#include "core/text.h"
#include "instructions/tokenizer.h"
#include "tools/command.h"
#include "tools/parse_args.h"

namespace {

void setupModelInit(CLI::App& parent) {
  struct Args {
    std::string data, out, config;
    std::uint64_t seed = 0;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "init",
      "Write a seeded, untrained agent model (both systems, one safetensors file) for a data "
      "set's vocabulary");
  cmd->add_option("--data", args->data, "data set folder (its vocab.json)")->required();
  cmd->add_option("--out", args->out, "model file to write (.safetensors)")->required();
  cmd->add_option("--config", args->config,
                  "agent config file (fsdvln.agent_config/1; default: the default sizes)");
  cmd->add_option("--seed", args->seed, "seed of the initial weights")->capture_default_str();
  cmd->callback([args] {
    namespace model = fsd::agent::model;
    const model::Config config =
        args->config.empty() ? model::Config{} : model::loadConfig(args->config);
    auto vocab = fsd::instructions::Tokenizer::load(args->data + "/vocab.json");
    const std::size_t words = vocab.size();
    const model::FsdModel m = model::FsdModel::initialized(config, std::move(vocab), args->seed);
    m.save(args->out);
    fsd::tools::printLine(args->out + ": untrained model for " + args->data + " (" +
                          std::to_string(words) + " tokens), seed " + std::to_string(args->seed) +
                          ", " + std::to_string(m.parameterCount()) + " parameters");
  });
}

void setupModelInfo(CLI::App& parent) {
  struct Args {
    std::string file;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "info",
      "Summarise an agent model file: configuration, parameters per part, normalisation, "
      "provenance");
  cmd->add_option("FILE", args->file,
                  "model file (fsdvln.agent_model/1, or a baseline's fsdvln.baseline_model/1)")
      ->required();
  cmd->add_flag("--json", args->json, "print fsdvln.model_info/1 JSON instead of text");
  cmd->callback([args] {
    // A baseline's file says so in its metadata; everything else is read as an agent model,
    // whose loader names what it expected.
    bool baseline = false;
    try {
      const auto meta = fsd::nn::readSafetensors(args->file).metadata;
      const auto it = meta.find("fsdvln");
      baseline = it != meta.end() && it->second == fsd::agent::baselines::kBaselineModelSchema;
    } catch (const std::exception&) {
    }
    if (baseline) {
      const auto m = fsd::agent::baselines::BaselineModel::load(args->file);
      std::cout << (args->json ? fsd::agent::baselines::baselineInfoJson(m, args->file)
                               : fsd::agent::baselines::baselineInfoText(m, args->file))
                << std::flush;
      return;
    }
    const auto m = fsd::agent::model::FsdModel::load(args->file);
    std::cout << (args->json ? fsd::agent::model::modelInfoJson(m, args->file)
                             : fsd::agent::model::modelInfoText(m, args->file))
              << std::flush;
  });
}

void setupModelAccuracy(CLI::App& parent) {
  struct Args {
    std::string file, data;
    int limit = 0, seeds = 1, sample_steps = 0, threads = 2;
    std::uint64_t seed = 0;
    bool blank_frames = false, blank_instruction = false, json = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = parent.add_subcommand(
      "accuracy",
      "Teacher-forced next-action accuracy of a model on a split's waypoints, and the spread of "
      "its sampled actions over seeds");
  cmd->add_option("FILE", args->file,
                  "model file (fsdvln.agent_model/1, or a baseline's fsdvln.baseline_model/1)")
      ->required();
  cmd->add_option("--data", args->data, "split file of a data set (e.g. DIR/val_unseen.jsonl)")
      ->required();
  cmd->add_option("--limit", args->limit, "the first N episodes (0 = all)")
      ->check(fsd::tools::integerFrom(0, 100000000));
  cmd->add_option("--seeds", args->seeds, "samples per waypoint")
      ->check(fsd::tools::integerFrom(1, 1024))
      ->capture_default_str();
  cmd->add_option("--sample-steps", args->sample_steps, "DDIM passes (0 = the model's K)")
      ->check(fsd::tools::integerFrom(0, 100));
  cmd->add_option("--seed", args->seed, "sampling seed")->capture_default_str();
  cmd->add_option("--threads", args->threads, "worker threads")
      ->check(fsd::tools::integerFrom(1, 256))
      ->capture_default_str();
  cmd->add_flag("--blank-frames", args->blank_frames, "every frame a constant mid-grey");
  cmd->add_flag("--blank-instruction", args->blank_instruction, "the empty instruction");
  cmd->add_flag("--json", args->json, "one JSON object instead of text");
  cmd->callback([args] {
    namespace train = fsd::agent::train;
    const auto m = fsd::agent::model::FsdModel::load(args->file);
    const std::string vocabFile =
        (std::filesystem::path(args->data).parent_path() / "vocab.json").string();
    if (std::filesystem::is_regular_file(vocabFile))
      m.checkVocabulary(fsd::instructions::Tokenizer::load(vocabFile), args->file, vocabFile);
    const train::TrainData data =
        train::loadSplitData(args->data, m.vocab, args->limit, m.config().slow.max_text_tokens);
    std::vector<int> all(data.episodes.size());
    std::iota(all.begin(), all.end(), 0);
    std::optional<train::FrameStore> frames;
    if (!args->blank_frames) {
      fsd::worlds::CameraConfig cam;
      cam.width = cam.height = m.config().slow.image_size;
      frames = train::FrameStore::render(data, all, cam, args->threads);
    }
    train::AccuracyOptions o;
    o.frames = frames ? &*frames : nullptr;
    o.blank_instruction = args->blank_instruction;
    o.seeds = args->seeds;
    o.sample_steps = args->sample_steps;
    o.threads = args->threads;
    o.seed = args->seed;
    const train::Accuracy a = train::teacherForcedAccuracy(m, data, all, o);
    if (args->json) {
      nlohmann::json j;
      j["schema"] = "fsdvln.accuracy/1";
      j["model"] = args->file;
      j["data"] = args->data;
      j["episodes"] = data.episodes.size();
      j["waypoints"] = a.waypoints;
      j["samples"] = a.samples;
      j["correct"] = a.correct;
      j["accuracy"] = a.rate();
      j["seeds"] = args->seeds;
      j["agreement"] = a.agreement;
      j["spread"] = {{"forward_m", a.spread[0]},
                     {"yaw_deg", a.spread[1]},
                     {"climb_m", a.spread[2]},
                     {"stop", a.spread[3]}};
      fsd::tools::printLine(j.dump());
      return;
    }
    fsd::tools::printLine(args->file + " on " + args->data + ": " +
                          std::to_string(data.episodes.size()) + " episodes, " +
                          std::to_string(a.waypoints) + " waypoints, accuracy " +
                          fsd::fixed(100 * a.rate(), 1) + " % (" + std::to_string(a.correct) + "/" +
                          std::to_string(a.samples) + ")");
    if (args->seeds > 1)
      fsd::tools::printLine("over " + std::to_string(args->seeds) + " seeds: agreement " +
                            fsd::fixed(100 * a.agreement, 1) + " %, spread forward " +
                            fsd::fixed(a.spread[0], 3) + " m, yaw " + fsd::fixed(a.spread[1], 3) +
                            " deg, climb " + fsd::fixed(a.spread[2], 3) + " m, stop " +
                            fsd::fixed(a.spread[3], 4));
  });
}

}  // namespace

FSDVLN_COMMAND("model", 10, setupModelInit);
FSDVLN_COMMAND("model", 20, setupModelInfo);
FSDVLN_COMMAND("model", 30, setupModelAccuracy);
