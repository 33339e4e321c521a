#include "agent/runtime/fsd_policy.h"

#include <opencv2/core.hpp>
#include <stdexcept>

#include "core/error.h"
#include "core/random.h"
#include "instructions/tokenizer.h"

namespace fsd::agent {

FsdPolicy::FsdPolicy(std::shared_ptr<const model::FsdModel> model, std::uint64_t seed,
                     int sampleSteps)
    : model_(std::move(model)), seed_(seed), fast_(model_->fastInference(sampleSteps)) {}

std::optional<worlds::CameraConfig> FsdPolicy::camera() const {
  worlds::CameraConfig c;
  c.width = c.height = model_->config().slow.image_size;
  return c;
}

void FsdPolicy::reset(const PolicyContext& context) {
  text_ = model_->net.slow.encodeText(model_->tokenize(context.instruction));
  const slow::Config& sc = model_->config().slow;
  buffer_ = std::make_unique<slow::VlsfBuffer>(sc.dim, sc.queries);
  tracker_.reset(fast::uavPose(context.start.position, context.start.yaw_deg));
  chunk_.clear();
  version_ = 0;
}

std::optional<sim::Action> FsdPolicy::act(const Observation& obs) {
  if (!buffer_) throw std::logic_error("FsdPolicy::act before reset");
  const sim::StepRecord& r = *obs.record;
  // The runner asks at every waypoint in order, so the record's action is the one executed last.
  if (r.step > 0) tracker_.update(*r.action, fast::uavPose(r.position, r.yaw_deg));
  if (r.step != int(tracker_.actions().size()))
    throw std::logic_error("FsdPolicy::act: step " + std::to_string(r.step) + " after " +
                           std::to_string(tracker_.actions().size()) + " actions");
  if (chunk_.empty()) {
    if (!obs.rgb) throw std::logic_error("FsdPolicy::act without a frame");
    const cv::Mat& m = *obs.rgb;
    const nn::Mat<float> vl =
        model_->net.slow.encodeFrame(text_, {m.data, m.cols, m.rows, long(m.step)});
    buffer_->publish(vl, r.step, r.sim_time_s);
    // Synchronous: the version just published is the newest, and the fast system takes it.
    if (buffer_->readIfNewer(version_, snapshot_)) {
      fast_.setContext(snapshot_.tokens, snapshot_.version);
      version_ = snapshot_.version;
    }
    const fast::FastInference::Chunk chunk = fast_.sample(tracker_.features(), tracker_.actions(),
                                                          mixSeed(seed_, std::uint64_t(r.step)));
    chunk_.assign(chunk.actions.begin(), chunk.actions.end());
  }
  const sim::Action next = chunk_.front();
  chunk_.pop_front();
  return next;
}

std::optional<std::uint64_t> FsdPolicy::vlsfVersion() const {
  if (version_ == 0) return std::nullopt;
  return version_;
}

namespace {

// The model of options (loaded when not shared), checked against the data set's vocabulary.
std::shared_ptr<const model::FsdModel> fsdModelFor(const PolicyOptions& options,
                                                   const std::string& policy) {
  if (options.model_path.empty()) throw Error("policy '" + policy + "' needs a `model` file");
  std::shared_ptr<const model::FsdModel> model = options.model;
  if (!model)
    model = std::make_shared<const model::FsdModel>(model::FsdModel::load(options.model_path));
  if (!options.dataset_vocab_path.empty()) {
    model->checkVocabulary(instructions::Tokenizer::load(options.dataset_vocab_path),
                           options.model_path, options.dataset_vocab_path);
  }
  return model;
}

}  // namespace

std::unique_ptr<Policy> makeFsdPolicy(const PolicyOptions& options) {
  return std::make_unique<FsdPolicy>(fsdModelFor(options, "fsd"), options.seed,
                                     options.sample_steps);
}

namespace {
// fsd with every frame blanked to the runtime's grey (the `blind` baseline): the slow system
// still runs, on a frame that carries nothing; no frame is rendered.
class BlindPolicy : public FsdPolicy {
 public:
  using FsdPolicy::FsdPolicy;
  std::string name() const override { return "blind"; }
  bool needsFrames() const override { return false; }
  std::optional<sim::Action> act(const Observation& observation) override {
    if (grey_.empty()) {
      const int s = model().config().slow.image_size;
      grey_ = cv::Mat(s, s, CV_8UC3, cv::Scalar::all(kBlankFrameLevel));
    }
    Observation o = observation;
    o.rgb = &grey_;
    return FsdPolicy::act(o);
  }

 private:
  cv::Mat grey_;
};

std::unique_ptr<Policy> makeBlindPolicy(const PolicyOptions& options) {
  return std::make_unique<BlindPolicy>(fsdModelFor(options, "blind"), options.seed,
                                       options.sample_steps);
}

void loadFsdModel(PolicyOptions& options) {
  if (!options.model && !options.model_path.empty())
    options.model =
        std::make_shared<const model::FsdModel>(model::FsdModel::load(options.model_path));
}

const bool kFsdRegistered = registerPolicy("fsd", makeFsdPolicy, loadFsdModel);
const bool kBlindRegistered = registerPolicy("blind", makeBlindPolicy, loadFsdModel);
}  // namespace

}  // namespace fsd::agent
