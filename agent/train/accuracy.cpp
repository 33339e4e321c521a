#include "agent/train/accuracy.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/parallel.h"
#include "core/random.h"

namespace fsd::agent::train {

namespace {

struct EpisodeTally {
  long long samples = 0, correct = 0;
  double agreement = 0;
  std::array<double, fast::kActionDim> spread{};
};

EpisodeTally tally(const model::FsdModel& model, const TrainData& data, int e,
                   const AccuracyOptions& o, fast::FastInference& fast,
                   const slow::RgbView& blank) {
  const EpisodeSamples& ep = data.episodes[std::size_t(e)];
  const slow::TextCache<float> text =
      model.net.slow.encodeText(o.blank_instruction ? model.tokenize("") : ep.tokens);
  EpisodeTally r;
  const int J = std::max(1, o.seeds);
  for (int t = 0; t < ep.length(); ++t) {
    fast.setContext(model.net.slow.encodeFrame(text, o.frames ? o.frames->frame(e, t) : blank));
    const std::vector<sim::Action> previous(ep.actions.begin(), ep.actions.begin() + t);
    std::array<int, sim::kActionCount> votes{};
    std::vector<fast::ActionVector> vectors;
    const std::uint64_t base = mixSeed(mixSeed(o.seed, std::uint64_t(e)), std::uint64_t(t));
    for (int j = 0; j < J; ++j) {
      const auto chunk = fast.sample(ep.states[std::size_t(t)], previous,
                                     J == 1 ? base : mixSeed(base, std::uint64_t(j)));
      const sim::Action a = chunk.actions.front();
      ++votes[std::size_t(sim::actionId(a))];
      vectors.push_back(chunk.vectors.front());
      ++r.samples;
      if (a == ep.actions[std::size_t(t)]) ++r.correct;
    }
    r.agreement += double(*std::max_element(votes.begin(), votes.end())) / J;
    for (int d = 0; d < fast::kActionDim; ++d) {
      double mean = 0, sq = 0;
      for (const auto& v : vectors) mean += v[std::size_t(d)] / J;
      for (const auto& v : vectors) sq += (v[std::size_t(d)] - mean) * (v[std::size_t(d)] - mean);
      r.spread[std::size_t(d)] += std::sqrt(sq / J);
    }
  }
  return r;
}

}  // namespace

Accuracy teacherForcedAccuracy(const model::FsdModel& model, const TrainData& data,
                               const std::vector<int>& episodes, const AccuracyOptions& o) {
  const int S = model.config().slow.image_size;
  const std::vector<std::uint8_t> grey(std::size_t(3 * S * S), 128);
  const slow::RgbView blank{grey.data(), S, S, 3L * S};
  std::vector<EpisodeTally> tallies(episodes.size());
  // One inference path per worker: FastInference holds per-call buffers.
  std::vector<std::optional<fast::FastInference>> fast(std::size_t(std::max(1, o.threads)));
  ParallelOptions po;
  po.threads = o.threads;
  parallelEpisodes(static_cast<long long>(episodes.size()), po, [&](int w, long long i) {
    auto& f = fast[std::size_t(w)];
    if (!f) f.emplace(model.fastInference(o.sample_steps));
    tallies[std::size_t(i)] = tally(model, data, episodes[std::size_t(i)], o, *f, blank);
  });
  Accuracy a;
  a.agreement = 0;
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    const EpisodeTally& t = tallies[i];
    a.samples += t.samples;
    a.correct += t.correct;
    a.agreement += t.agreement;
    for (int d = 0; d < fast::kActionDim; ++d) a.spread[std::size_t(d)] += t.spread[std::size_t(d)];
    a.waypoints += data.episodes[std::size_t(episodes[i])].length();
  }
  if (a.waypoints > 0) {
    a.agreement /= double(a.waypoints);
    for (double& s : a.spread) s /= double(a.waypoints);
  } else {
    a.agreement = 1;
  }
  return a;
}

}  // namespace fsd::agent::train
