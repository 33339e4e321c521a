// What training learns from: every waypoint of the train split's episodes as a sample — the
// frame at waypoint t (rendered at the model's input size, frames.h), the instruction, the
// state s_t, the previous actions, and the target chunk a_t .. a_{t+H-1} with its mask past the
// stop — and the batches drawn from them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "agent/fast/actions.h"
#include "agent/fast/state.h"
#include "agent/train/train_config.h"
#include "core/random.h"
#include "instructions/tokenizer.h"
#include "sim/episode.h"
#include "worlds/camera.h"
#include "worlds/world.h"

namespace fsd::agent::train {

// One episode as training sees it; waypoint t (0 .. L-1) is where action t is chosen.
struct EpisodeSamples {
  std::string episode_id;
  int world = 0;                          // index into TrainData::worlds
  std::vector<int> tokens;                // <bos> words <eos>, as the model tokenizes
  std::vector<sim::Action> actions;       // the reference actions, stop last (L of them)
  std::vector<worlds::Pose> poses;        // waypoint t's pose
  std::vector<fast::StateVector> states;  // s_t: what the tracker knows at waypoint t
  int length() const { return int(actions.size()); }
};

struct TrainData {
  std::string folder;  // the data set folder ("" for episodes made in memory)
  std::vector<std::string> world_files;
  std::vector<worlds::World> worlds;
  std::vector<EpisodeSamples> episodes;
  instructions::Tokenizer vocab;
  std::string train_sha256;  // of train.jsonl ("" in memory)
  std::string vocab_sha256;
};

// Episodes in memory (tests, the learning check): each episode's world is looked up in
// `worlds` by its `world` field. `maxTextTokens` cuts instructions as FsdModel::tokenize does.
TrainData makeTrainData(const std::vector<sim::Episode>& episodes,
                        const std::vector<std::pair<std::string, worlds::World>>& worlds,
                        instructions::Tokenizer vocab, int maxTextTokens);

// The train split of a data set folder (DIR/train.jsonl, DIR/vocab.json, DIR/worlds/*): the
// first `limit` episodes (0 = all). A folder without a train split, an empty one, or an
// episode without reference actions and path: one-line fsd::Error naming the file.
TrainData loadTrainData(const std::string& folder, int limit, int maxTextTokens);
// Any split file (val_seen.jsonl, ...) read the same way, tokenized with `vocab` (a model's).
TrainData loadSplitData(const std::string& file, instructions::Tokenizer vocab, int limit,
                        int maxTextTokens);

// Global adaptive normalisation (paper Sec. 3.3): per-dimension mean and std over every
// waypoint of the data (actions: every reference action; states: every s_t), clipped to the
// [low_percentile, high_percentile] range, which for actions is widened to hold every
// primitive. `source` names the data in the model file.
fast::Normalization fitNormalization(const TrainData& data, const std::string& source);

// The state dimensions' std floors (forward/left/up 1 m, sin/cos 0.05, altitude 1 m, turns
// 0.5, since_turn 1 m, steps 1): a dimension that the data holds constant must not divide by 0.
const std::vector<double>& stateMinStd();

// One waypoint of one episode.
struct SampleRef {
  int episode = 0;
  int t = 0;
};

// The waypoints of one batch, grouped by episode: `groups` episodes of the stage's set, each
// with `perEpisode` waypoints drawn without replacement by weight (stop_weight for the stop,
// turn_weight for turns, 1 otherwise; with replacement when an episode is shorter than
// perEpisode). Episodes come from a permutation of `episodeSet` per epoch; the whole draw is a
// function of (seed, step) alone, so a resumed run draws the same batches.
std::vector<std::vector<SampleRef>> drawBatch(const TrainData& data,
                                              const std::vector<int>& episodeSet,
                                              const TrainConfig& config, int groups, int perEpisode,
                                              std::uint64_t seed, int step);

// TW-MSE's weight of waypoint t of an episode of L actions (TrainConfig::tw_max); 1 for MSE.
double timeWeight(const TrainConfig& config, int t, int length);

// The instruction's ids with each word replaced by <unk> with probability rate (<bos>, <eos>
// kept).
std::vector<int> dropWords(const std::vector<int>& tokens, double rate, Rng& rng);

}  // namespace fsd::agent::train
