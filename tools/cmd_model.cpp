// `fsdvln model init|info`: make an untrained agent model for a data set's vocabulary, and
// summarise a model file.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <iostream>

#include "agent/model/fsd_model.h"
#include "agent/model/model_info.h"
#include "instructions/tokenizer.h"
#include "tools/command.h"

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
  cmd->add_option("FILE", args->file, "model file (fsdvln.agent_model/1)")->required();
  cmd->add_flag("--json", args->json, "print fsdvln.model_info/1 JSON instead of text");
  cmd->callback([args] {
    const auto m = fsd::agent::model::FsdModel::load(args->file);
    std::cout << (args->json ? fsd::agent::model::modelInfoJson(m, args->file)
                             : fsd::agent::model::modelInfoText(m, args->file))
              << std::flush;
  });
}

}  // namespace

FSDVLN_COMMAND("model", 10, setupModelInit);
FSDVLN_COMMAND("model", 20, setupModelInfo);
