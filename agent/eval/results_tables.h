// `fsdvln table 1` and `fsdvln table 4`: the paper's result tables, each one evaluation
// (evaluation.h) per row and split into DIR/runs/SPLIT/ROW, then the table from their
// summaries. Table 1: every baseline (random, seq2seq, cma, reactive, blind), fsd lockstep and
// async, and the oracle; Table 4: fsd with action chunks of H = 1, 2 and 4. Each table states
// its data set (every split file's SHA-256 and size), the convention, the seed, each row's mode
// and model file with its SHA-256, so that its own header reproduces it; the lockstep rows are
// the same numbers for the same command. An evaluation made elsewhere (a Python policy's, or an
// earlier `fsdvln eval`) joins as a row of its own from its episodes.jsonl, checked to hold the
// same episodes and convention before anything flies. Formats: docs/formats.md ("Result tables").
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "sim/metrics.h"

namespace fsd::agent::eval {

// `--eval ROW=DIR`: DIR holds an episodes.jsonl as `fsdvln eval` writes it (its summary.json,
// when there, gives only the policy's name); the folder is read, never flown, never copied.
struct ExternalEval {
  std::string row;  // letters, digits, '_', '-'; not a row of the table
  std::string dir;
};

struct ResultsConfig {
  std::string data;  // the data set folder: DATA/SPLIT.jsonl for each split
  std::vector<std::string> splits = {"val_seen", "val_unseen"};
  std::string models = "models";             // where a row's default model file is
  std::map<std::string, std::string> model;  // row -> model file, instead of the default
  std::vector<std::string> rows;             // only these rows, in the table's order; empty: all
  // After the table's rows, in the order first given; a row may be given once per split, each
  // folder holding the first N episodes (N: `limit` or the whole file) of exactly one split.
  std::vector<ExternalEval> external;
  std::optional<long long> limit;  // the first N episodes of each split
  std::uint64_t seed = 0;
  sim::MetricConvention convention = sim::MetricConvention::Textbook;
  double time_scale = 0.01;  // the async row's
  int threads = 2;           // every row but async (one episode at a time, three threads)
  std::string out;
  bool force = false;
};

// A row of a table: what flies, with which model (a file name in ResultsConfig::models, "" for
// none) and in which mode.
struct ResultsRow {
  std::string key, label, policy, model_file;
  std::string mode = "lockstep";  // lockstep or async (fsd and blind fly through the runtime)
};
const std::vector<ResultsRow>& table1Rows();
const std::vector<ResultsRow>& table4Rows();

struct ResultsReport {
  std::string markdown;  // DIR/tableN.md
  std::string summary;   // one line for people
};

// Writes DIR/tableN.md, DIR/tableN.csv, DIR/tableN.json and DIR/runs/SPLIT/ROW/ (each an
// evaluation folder). fsd::Error before any work for a missing split or model file, an unknown
// row, an external folder that does not fit (its episodes, their order, its convention, a
// malformed line, a row name taken); `progress` gets a line per evaluation.
ResultsReport resultsTable(int table, const ResultsConfig& config,
                           const std::function<void(const std::string&)>& progress = {});

}  // namespace fsd::agent::eval
