#include "agent/runtime/baseline_policies.h"

#include <opencv2/core.hpp>
#include <stdexcept>

#include "agent/model/model_file.h"
#include "core/error.h"
#include "instructions/tokenizer.h"

namespace fsd::agent {

using baselines::Kind;

BaselinePolicy::BaselinePolicy(std::shared_ptr<const baselines::BaselineModel> model,
                               std::uint64_t seed)
    : model_(std::move(model)), seed_(seed) {}

std::string BaselinePolicy::name() const {
  return baselines::toString(model_->kind());
}

bool BaselinePolicy::needsFrames() const {
  return model_->kind() != Kind::Random;
}

std::optional<worlds::CameraConfig> BaselinePolicy::camera() const {
  if (!needsFrames()) return std::nullopt;
  worlds::CameraConfig c;
  c.width = c.height = model_->config().imageSize();
  return c;
}

void BaselinePolicy::reset(const PolicyContext& context) {
  rng_ = Rng(seed_);
  tracker_.reset(fast::uavPose(context.start.position, context.start.yaw_deg));
  tokens_ = model_->tokenize(context.instruction);
  if (model_->recurrent) {
    net_ = *model_->recurrent;
    net_->begin(tokens_);
  }
  if (model_->reactive) text_ = model_->reactive->slow.encodeText(tokens_);
}

std::optional<sim::Action> BaselinePolicy::act(const Observation& obs) {
  const sim::StepRecord& r = *obs.record;
  if (r.step > 0) tracker_.update(*r.action, fast::uavPose(r.position, r.yaw_deg));
  if (model_->kind() == Kind::Random) {
    if (rng_.chance(model_->stopProbability())) return sim::Action::Stop;
    return sim::kAllActions[std::size_t(rng_.integer(1, sim::kActionCount - 1))];
  }
  if (!obs.rgb) throw std::logic_error("BaselinePolicy::act without a frame");
  const cv::Mat& m = *obs.rgb;
  const slow::RgbView frame{m.data, m.cols, m.rows, long(m.step)};
  nn::Mat<float> state(fast::kStateDim, 1);
  model_->normalization.state.normalize(tracker_.features().data(), state.data());
  nn::Mat<float> logits;
  if (net_) {
    const int previous = tracker_.actions().empty() ? baselines::kStartAction
                                                    : sim::actionId(tracker_.actions().back());
    logits =
        net_->step(slow::imageColumn<float>(frame, model_->config().imageSize()), state, previous);
  } else {
    logits = model_->reactive->logits(text_, frame, state);
  }
  Eigen::Index best = 0;
  logits.col(0).maxCoeff(&best);
  return *sim::actionFromId(int(best));
}

std::unique_ptr<Policy> makeBaselinePolicy(const std::string& name, const PolicyOptions& options) {
  std::shared_ptr<const baselines::BaselineModel> model = options.baseline;
  if (!model) {
    if (options.model_path.empty())
      throw Error("policy '" + name + "' needs a `model` file (models/" + name +
                  ".safetensors, or one `fsdvln train --model " + name + "` made)");
    model = std::make_shared<const baselines::BaselineModel>(
        baselines::BaselineModel::load(options.model_path));
  }
  if (name != baselines::toString(model->kind()))
    throw Error(options.model_path + ": a model of policy '" + baselines::toString(model->kind()) +
                "', not of '" + name + "'");
  if (!options.dataset_vocab_path.empty() && model->kind() != Kind::Random)
    model::checkSameVocabulary(model->vocab,
                               instructions::Tokenizer::load(options.dataset_vocab_path),
                               options.model_path, options.dataset_vocab_path);
  return std::make_unique<BaselinePolicy>(std::move(model), options.seed);
}

namespace {

void loadBaseline(PolicyOptions& options) {
  if (!options.baseline && !options.model_path.empty())
    options.baseline = std::make_shared<const baselines::BaselineModel>(
        baselines::BaselineModel::load(options.model_path));
}

bool registerBaselines() {
  for (Kind k : {Kind::Random, Kind::Reactive, Kind::Seq2Seq, Kind::Cma}) {
    const std::string name = baselines::toString(k);
    registerPolicy(
        name, [name](const PolicyOptions& o) { return makeBaselinePolicy(name, o); }, loadBaseline);
  }
  return true;
}

const bool kRegistered = registerBaselines();

}  // namespace

}  // namespace fsd::agent
