// The training loss curves (the paper's Figure 5): reading a run's loss.csv, which the trainer
// writes, measuring how much a curve oscillates about its trend, and drawing one panel per run
// side by side so that runs trained with MSE and TW-MSE can be compared.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace fsd::agent::train {

// The header of loss.csv, exactly.
inline constexpr const char* kLossCsvHeader = "stage,step,loss,lr,grad_norm,samples_per_s";

// One logged optimiser step of loss.csv.
struct LossRow {
  int stage = 1;       // 1: end to end; 2: the fast system fine-tuned
  long long step = 0;  // optimiser steps from 1 over the whole run (stage 2 continues the count)
  double loss = 0, lr = 0, grad_norm = 0, samples_per_s = 0;
  int line = 0;  // in the file, for messages
};

// Parses loss.csv text strictly: the header exactly, then one row of 6 fields per line; stage
// 1 or 2 and never back from 2 to 1; step an integer >= 1 and increasing; the four numbers
// finite and >= 0; at least one row. Throws fsd::Error "LABEL:LINE: FIELD: expected ..., got
// ..." (LABEL: the file).
std::vector<LossRow> parseLossCsv(const std::string& text, const std::string& label);
std::vector<LossRow> readLossCsv(const std::string& path);

// How a curve is summarised (docs/internals/figures.md). With n rows:
//  - window: round(n / 20), plus one when even, at least 5 (n = 1000: 51; n = 100: 5);
//  - trend[i]: the mean of the losses within window / 2 rows of row i on both sides, among the
//    rows of row i's stage (a stage boundary is a jump the trend must not smooth over); near
//    either end of a stage the window is cut short there;
//  - oscillation: the median over rows with a full window (and trend > 0) of
//    |loss - trend| / trend: scale-free (7 x the loss gives the same), ~0 for a smooth curve,
//    a for a curve that alternates by +-a about it; nullopt when no row has a full window;
//  - final_loss: the mean of the trend over the last max(1, ceil(n / 10)) rows.
struct LossSummary {
  std::size_t rows = 0, window = 0;
  std::vector<double> trend;  // one per row
  double final_loss = 0;
  std::optional<double> oscillation;
};
LossSummary summarizeLoss(const std::vector<LossRow>& rows);

enum class StageFilter { All, Stage1, Stage2 };
const char* toString(StageFilter s);  // "all", "1", "2"
std::optional<StageFilter> parseStageFilter(const std::string& word);

// A run folder: RUN/loss.csv (required) and RUN/train_config.json (optional; its "loss",
// "mse" or "tw_mse", names the panel).
struct LossRun {
  std::string dir, name;  // name: the folder's last component
  // "mse", "tw_mse", "cross_entropy" (a baseline), or empty without train_config.json
  std::string loss_kind;
  std::vector<LossRow> rows;
};
// Throws fsd::Error naming RUN/loss.csv (missing, malformed, or no row of the stage `filter`
// keeps) or RUN/train_config.json (not JSON, "loss" not one of the two words).
LossRun loadLossRun(const std::string& dir, StageFilter filter);

struct LossFigureConfig {
  StageFilter stage = StageFilter::All;
  bool log_y = false;  // every loss of every run must then be > 0
};

inline constexpr int kLossPanelWidth = 560, kLossPanelHeight = 420;  // pixels per panel

// Draws one panel per run, left to right, with (a), (b), ... titles and a y range shared by all
// panels, and writes the PNG atomically (kLossPanelWidth x runs by kLossPanelHeight). Returns
// each run's summary, in order.
std::vector<LossSummary> writeLossFigure(const std::vector<LossRun>& runs,
                                         const LossFigureConfig& config, const std::string& path);

// "RUN: 1200 rows, final loss 0.0412, oscillation 0.083" (oscillation "n/a" without a full
// window).
std::string lossSummaryLine(const LossRun& run, const LossSummary& s);

}  // namespace fsd::agent::train
