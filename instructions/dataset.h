// The navigation data set: `fsdvln dataset build|stats|verify`. A build makes N episodes over
// the given worlds on several threads (each episode seeded from (seed, index), so thread timing
// never changes a byte), splits them into train / val_seen / val_unseen (the unseen style's
// worlds never reach training), builds the vocabulary from train, and writes everything into a
// temporary folder that is renamed into place. Verify replays every reference through the
// simulator configured as the manifest says; stats gives the paper's Figure 3 and more.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/parallel.h"
#include "core/staging.h"
#include "instructions/episode_builder.h"
#include "sim/simulator.h"
#include "worlds/words.h"

namespace fsd::instructions {

inline constexpr const char* kManifestSchema = "fsdvln.manifest/1";
inline constexpr const char* kDatasetTool = "fsdvln " FSDVLN_VERSION;
inline constexpr const char* kSplitNames[3] = {"train", "val_seen", "val_unseen"};
// A build keeps every episode in memory until it writes them (~3 KB each), and a split file
// must stay under the input cap (fsd::kMaxInputFileBytes, 1 GiB) for verify and stats to read it
// back: 200,000 episodes of ~2 KB a line make a train split of ~400 MB, with room for longer
// paths (6.7 times the 30,000-episode build: ~25 minutes on two threads).
inline constexpr long long kMaxDatasetEpisodes = 200000;
// What --force may replace: a folder whose manifest.json has kManifestSchema and that holds
// nothing else than what a build writes.
const FolderKind& datasetKind();

// A unique file name under worlds/ for a copy of world file `source` in a self-contained folder:
// "worlds/" + the source's name, "-2", "-3" ... on a clash with `taken` (which it joins).
std::string worldFileName(const std::string& source, std::vector<std::string>& taken);

struct DatasetConfig {
  std::vector<std::string> worlds;  // world files
  long long episodes = 1000;        // in all splits together
  std::uint64_t seed = 0;
  worlds::Style unseen_style = worlds::Style::Harbor;
  double val_seen_fraction = 0.1;
  double val_unseen_fraction = 0.1;
  int threads = 2;
  bool force = false;  // replace an existing output folder
  std::string out;
  EpisodeConfig episode;
  sim::Simulator::Config simulator;
};

// Called now and then from the calling thread while the episodes are built or replayed (never
// concurrently), as fsd::parallelEpisodes calls it, and once more at the end with done == total.
using ProgressFn = fsd::ProgressFn;

struct DatasetSummary {
  long long counts[3] = {0, 0, 0};  // per split, in kSplitNames order
  std::size_t vocab_size = 0;
  BuildCounters counters;
  std::vector<std::string> warnings;
};

// Throws fsd::Error (one line) for bad inputs: no worlds, an unreadable world, an existing
// folder without `force`, no world left for training, a world where no episode can be made.
// Under mpirun (core/cluster.h) every rank calls it alike: episode i is built on rank i mod R,
// rank 0 gathers them and alone writes the folder (the same bytes as one process), and every
// rank returns the same summary; a failure on any rank is every rank's
// (cluster::AgreedError, an episode's named with its rank and index).
DatasetSummary buildDataset(const DatasetConfig& config, const ProgressFn& progress = nullptr);

struct SplitVerification {
  std::string split;
  long long episodes = 0, successes = 0, collisions = 0, mismatches = 0;
  long long failed = 0;  // episodes that did not succeed, collided or mismatched
  double max_position_error_m = 0, max_yaw_error_deg = 0;
  std::vector<std::string> failures;  // "episode_id: what went wrong", the first few
};

// Replays every reference of one split (or of every split the manifest names) with the
// manifest's simulator. Throws fsd::Error when a split file is missing, holds another count than
// the manifest's, or nothing is left to replay: a data set verifies only when all of it does.
std::vector<SplitVerification> verifyDataset(const std::string& dir,
                                             const std::optional<std::string>& split,
                                             int threads = 2, const ProgressFn& progress = nullptr);
std::string verificationText(const std::vector<SplitVerification>& splits);

struct Histogram {
  double bin_width = 1, first_bin = 0;
  // Bins (lo, hi] instead of [lo, hi): lengths are sums of 3 m moves and sit on bin edges, and a
  // 150 m path belongs with the 140-150 m bar.
  bool right_closed = false;
  std::vector<long long> counts;
};

struct DatasetStatistics {
  long long episodes = 0;
  std::vector<std::pair<std::string, long long>> split_counts;
  Histogram path_length_m, action_count, instruction_words;
  double mean_length_m = 0, mean_actions = 0, mean_words = 0;
  double within_50_150 = 0, within_20_50 = 0, with_turn = 0;  // fractions
  bool has_vocab = false;  // vocab.json was there; the vocabulary figures are 0 without it
  std::size_t vocab_size = 0;
  long long train_tokens = 0;
  double val_oov_rate = 0;           // tokens of val splits that encode as <unk>
  double distinct_instructions = 0;  // fraction of unique texts
  std::vector<std::pair<std::string, long long>> action_totals;
};

// Summarises the splits the manifest names (the split files there without a manifest). A
// missing split file, a count other than the manifest's, a missing manifest or vocabulary is a
// warning (fsd::warn) and the text says so; no episodes at all is an fsd::Error.
DatasetStatistics datasetStatistics(const std::string& dir);
std::string statisticsText(const DatasetStatistics& s);
// The Figure 3 panels (trajectory length, action count) and instruction length, as a PNG.
void writeStatisticsPng(const DatasetStatistics& s, const std::string& path);

}  // namespace fsd::instructions
