#include "agent/train/accuracy.h"

#include "core/random.h"

namespace fsd::agent::train {

Accuracy teacherForcedAccuracy(const model::FsdModel& model, const TrainData& data,
                               const std::vector<int>& episodes, const FrameStore* frames,
                               bool blankInstruction, std::uint64_t seed) {
  const int S = model.config().slow.image_size;
  const std::vector<std::uint8_t> grey(std::size_t(3 * S * S), 128);
  const slow::RgbView blank{grey.data(), S, S, 3L * S};
  fast::FastInference fast = model.fastInference();
  Accuracy a;
  for (int e : episodes) {
    const EpisodeSamples& ep = data.episodes[std::size_t(e)];
    const slow::TextCache<float> text =
        model.net.slow.encodeText(blankInstruction ? model.tokenize("") : ep.tokens);
    for (int t = 0; t < ep.length(); ++t) {
      fast.setContext(model.net.slow.encodeFrame(text, frames ? frames->frame(e, t) : blank));
      const std::vector<sim::Action> previous(ep.actions.begin(), ep.actions.begin() + t);
      const auto chunk = fast.sample(ep.states[std::size_t(t)], previous,
                                     mixSeed(mixSeed(seed, std::uint64_t(e)), std::uint64_t(t)));
      ++a.samples;
      if (chunk.actions.front() == ep.actions[std::size_t(t)]) ++a.correct;
    }
  }
  return a;
}

}  // namespace fsd::agent::train
