#include "agent/runtime/environment.h"

#include <opencv2/core.hpp>

#include "render/gl_context.h"
#include "render/scene_renderer.h"

namespace fsd::agent {

struct Environment::Render {
  std::unique_ptr<render::GlContext> context;
  std::unique_ptr<render::SceneRenderer> renderer;
  cv::Mat frame;
};

Environment::Environment(worlds::World world, EnvironmentConfig config)
    : config_(std::move(config)),
      camera_(config_.camera),
      sim_(std::make_unique<sim::Simulator>(std::move(world), config_.sim)) {}

Environment::~Environment() {
  // The renderer's GL objects die with the context that made them: renderer first.
  if (render_) {
    if (render_->context) render_->context->makeCurrent();
    render_->renderer.reset();
    render_->context.reset();
  }
}

Environment::Render& Environment::renderer() {
  if (!render_) {
    auto r = std::make_unique<Render>();
    r->context = render::GlContext::create();
    r->renderer = std::make_unique<render::SceneRenderer>(sim_->world());
    render_ = std::move(r);
  } else {
    // Several environments may render on one thread (an evaluation keeps one per world): the
    // context current is the last one made or used, not necessarily this one's.
    render_->context->makeCurrent();
  }
  return *render_;
}

void Environment::frame(const worlds::Camera& camera, const worlds::Pose& pose, cv::Mat& out) {
  renderer().renderer->render(camera, pose, out);
}

const cv::Mat& Environment::frame(const worlds::Pose& pose) {
  Render& r = renderer();
  r.renderer->render(camera_, pose, r.frame);
  return r.frame;
}

const cv::Mat& Environment::frame() {
  return frame(sim_->pose());
}

sim::DepthImage Environment::depth(const worlds::Pose& pose) const {
  return sim_->castDepthImage(pose, config_.camera);
}

sim::DepthImage Environment::depth() const {
  return depth(sim_->pose());
}

bool Environment::rendererStarted() const {
  return render_ != nullptr;
}

}  // namespace fsd::agent
