#include "agent/train/samples.h"

#include <algorithm>
#include <filesystem>
#include <map>

#include "agent/model/fsd_model.h"
#include "core/error.h"
#include "core/files.h"
#include "core/sha256.h"
#include "worlds/world_json.h"

namespace fsd::agent::train {

namespace {

fast::UavPose uavPose(const worlds::Pose& p) {
  // Altitude above the ground plane z = 0, as the policy's tracker takes it (fsd_policy.cpp).
  return {p.position, p.yaw, p.position.z};
}

EpisodeSamples samplesOf(const sim::Episode& e, int world, const instructions::Tokenizer& vocab,
                         int maxTextTokens, const std::string& label) {
  const std::size_t L = e.reference_actions.size();
  if (L == 0 || e.reference_actions.back() != sim::Action::Stop)
    throw Error(label + ": episode " + e.episode_id +
                ": /reference_actions: expected actions ending with stop");
  if (e.reference_path.size() != L)
    throw Error(label + ": episode " + e.episode_id + ": /reference_path: expected " +
                std::to_string(L) + " poses (one per action but the stop), got " +
                std::to_string(e.reference_path.size()));
  EpisodeSamples s;
  s.episode_id = e.episode_id;
  s.world = world;
  s.tokens = model::tokenizeInstruction(vocab, e.instruction, maxTextTokens);
  s.actions = e.reference_actions;
  for (const sim::FilePose& p : e.reference_path)
    s.poses.push_back({p.position, worlds::degToRad(p.yaw_deg)});
  fast::ProgressTracker tracker;
  tracker.reset(uavPose(s.poses[0]));
  for (std::size_t t = 0; t < L; ++t) {
    if (t > 0) tracker.update(s.actions[t - 1], uavPose(s.poses[t]));
    s.states.push_back(tracker.features());
  }
  return s;
}

}  // namespace

TrainData makeTrainData(const std::vector<sim::Episode>& episodes,
                        const std::vector<std::pair<std::string, worlds::World>>& worlds,
                        instructions::Tokenizer vocab, int maxTextTokens) {
  TrainData d;
  d.vocab = std::move(vocab);
  for (const auto& [name, w] : worlds) {
    d.world_files.push_back(name);
    d.worlds.push_back(w);
  }
  for (const sim::Episode& e : episodes) {
    const auto it = std::find(d.world_files.begin(), d.world_files.end(), e.world);
    if (it == d.world_files.end())
      throw Error("episode " + e.episode_id + ": /world: no world called " + e.world);
    d.episodes.push_back(
        samplesOf(e, int(it - d.world_files.begin()), d.vocab, maxTextTokens, "episodes"));
  }
  if (d.episodes.empty()) throw Error("episodes: expected at least one training episode");
  return d;
}

TrainData loadTrainData(const std::string& folder, int limit, int maxTextTokens) {
  namespace fs = std::filesystem;
  const std::string file = (fs::path(folder) / "train.jsonl").string();
  if (!fs::is_regular_file(file))
    throw Error(folder + ": expected a data set folder with a train split (train.jsonl), found " +
                (fs::exists(folder) ? "none" : "no such folder"));
  const std::string vocabFile = (fs::path(folder) / "vocab.json").string();
  TrainData d = loadSplitData(file, instructions::Tokenizer::load(vocabFile), limit, maxTextTokens);
  d.folder = folder;
  d.vocab_sha256 = sha256File(vocabFile);
  return d;
}

TrainData loadSplitData(const std::string& file, instructions::Tokenizer vocab, int limit,
                        int maxTextTokens) {
  TrainData d;
  d.vocab = std::move(vocab);
  d.train_sha256 = sha256File(file);
  std::vector<sim::Episode> eps = sim::loadEpisodes(file);
  if (eps.empty()) throw Error(file + ": expected at least one episode, the split is empty");
  if (limit > 0 && std::size_t(limit) < eps.size()) eps.resize(std::size_t(limit));
  std::map<std::string, int> worldIndex;
  for (const sim::Episode& e : eps) {
    auto it = worldIndex.find(e.world_path);
    if (it == worldIndex.end()) {
      it = worldIndex.emplace(e.world_path, int(d.worlds.size())).first;
      d.world_files.push_back(e.world);
      d.worlds.push_back(worlds::loadWorld(e.world_path));
    }
    d.episodes.push_back(samplesOf(e, it->second, d.vocab, maxTextTokens, file));
  }
  return d;
}

const std::vector<double>& stateMinStd() {
  static const std::vector<double> s = {1, 1, 1, 0.05, 0.05, 1, 0.5, 1, 1};
  return s;
}

fast::Normalization fitNormalization(const TrainData& data, const std::string& source) {
  fast::Normalization n = fast::defaultNormalization();
  std::vector<std::vector<double>> actions, states;
  for (const EpisodeSamples& e : data.episodes)
    for (int t = 0; t < e.length(); ++t) {
      const fast::ActionVector a = fast::encodeAction(e.actions[std::size_t(t)]);
      actions.emplace_back(a.begin(), a.end());
      const fast::StateVector& s = e.states[std::size_t(t)];
      states.emplace_back(s.begin(), s.end());
    }
  n.action = fast::fitNormalizer(actions, n.low_percentile, n.high_percentile,
                                 fast::primitiveVectors(), fast::actionMinStd());
  n.state = fast::fitNormalizer(states, n.low_percentile, n.high_percentile, {}, stateMinStd());
  n.source = source;
  return n;
}

double timeWeight(const TrainConfig& config, int t, int length) {
  if (config.loss == Loss::Mse || length <= 1) return 1;
  return 1 + (config.tw_max - 1) * double(t) / double(length - 1);
}

std::vector<int> dropWords(const std::vector<int>& tokens, double rate, Rng& rng) {
  std::vector<int> out = tokens;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const bool special =
        out[i] == instructions::Tokenizer::kBos || out[i] == instructions::Tokenizer::kEos;
    // One draw per token whatever its kind, so the stream does not depend on the words.
    if (rng.chance(rate) && !special) out[i] = instructions::Tokenizer::kUnk;
  }
  return out;
}

namespace {

double waypointWeight(const TrainConfig& c, sim::Action a) {
  if (a == sim::Action::Stop) return c.stop_weight;
  if (a == sim::Action::TurnLeft || a == sim::Action::TurnRight) return c.turn_weight;
  return 1;
}

std::vector<int> epochOrder(const std::vector<int>& set, std::uint64_t seed, long long epoch) {
  std::vector<int> order = set;
  Rng rng(mixSeed(seed, std::uint64_t(epoch)));
  for (std::size_t i = order.size(); i > 1; --i)
    std::swap(order[i - 1], order[std::size_t(rng.integer(0, int(i) - 1))]);
  return order;
}

}  // namespace

std::vector<std::vector<SampleRef>> drawBatch(const TrainData& data,
                                              const std::vector<int>& episodeSet,
                                              const TrainConfig& config, int groups, int perEpisode,
                                              std::uint64_t seed, int step) {
  const auto n = static_cast<long long>(episodeSet.size());
  std::vector<std::vector<SampleRef>> batch;
  long long cachedEpoch = -1;
  std::vector<int> order;
  const std::uint64_t orderSeed = mixSeed(seed, 0x0E0C);
  for (int g = 0; g < groups; ++g) {
    const long long idx = static_cast<long long>(step) * groups + g;
    const long long epoch = idx / n;
    if (epoch != cachedEpoch) {
      order = epochOrder(episodeSet, orderSeed, epoch);
      cachedEpoch = epoch;
    }
    const int ep = order[std::size_t(idx % n)];
    const EpisodeSamples& e = data.episodes[std::size_t(ep)];
    Rng rng(mixSeed(mixSeed(seed, std::uint64_t(step)), std::uint64_t(g)));
    std::vector<double> w;
    for (sim::Action a : e.actions) w.push_back(waypointWeight(config, a));
    std::vector<SampleRef> group;
    const bool replace = e.length() < perEpisode;
    for (int k = 0; k < perEpisode; ++k) {
      double total = 0;
      for (double x : w) total += x;
      double u = rng.uniform() * total;
      int t = -1, last = 0;
      for (int i = 0; i < e.length() && t < 0; ++i) {
        const double wi = w[std::size_t(i)];
        if (wi <= 0) continue;
        last = i;
        if (u < wi) t = i;
        u -= wi;
      }
      // Rounding may leave u past the last weight: the last waypoint still in play.
      if (t < 0) t = last;
      group.push_back({ep, t});
      if (!replace) w[std::size_t(t)] = 0;
    }
    std::sort(group.begin(), group.end(),
              [](const SampleRef& a, const SampleRef& b) { return a.t < b.t; });
    batch.push_back(std::move(group));
  }
  return batch;
}

}  // namespace fsd::agent::train
