// The environment a policy flies in: the simulator (collisions, clearance, ray-cast depth) and,
// only when someone asks for a frame, the renderer. The GL context is made on first use, on the
// calling thread, and all frames must then be taken on that thread. Several environments may
// render on one thread: each makes its own context current before it draws.
#pragma once

#include <memory>

#include "sim/simulator.h"
#include "worlds/camera.h"
#include "worlds/world.h"

namespace cv {
class Mat;
}

namespace fsd::agent {

struct EnvironmentConfig {
  sim::Simulator::Config sim;
  worlds::CameraConfig camera;  // frames and dumped depth
};

class Environment {
 public:
  Environment(worlds::World world, EnvironmentConfig config = {});
  ~Environment();
  Environment(const Environment&) = delete;
  Environment& operator=(const Environment&) = delete;

  sim::Simulator& sim() { return *sim_; }
  const sim::Simulator& sim() const { return *sim_; }
  const worlds::World& world() const { return sim_->world(); }
  const EnvironmentConfig& config() const { return config_; }
  const worlds::Camera& camera() const { return camera_; }

  // The RGB frame (CV_8UC3) of `pose` or of the current pose; the buffer is reused by the next
  // call, so copy what you keep.
  const cv::Mat& frame(const worlds::Pose& pose);
  const cv::Mat& frame();
  // The RGB frame of `pose` seen through another camera (a policy's own), into `out`.
  void frame(const worlds::Camera& camera, const worlds::Pose& pose, cv::Mat& out);
  // Ray-cast depth (sim/) with the frame camera.
  sim::DepthImage depth(const worlds::Pose& pose) const;
  sim::DepthImage depth() const;
  bool rendererStarted() const;

 private:
  struct Render;
  Render& renderer();  // made on first use
  EnvironmentConfig config_;
  worlds::Camera camera_;
  std::unique_ptr<sim::Simulator> sim_;
  std::unique_ptr<Render> render_;
};

}  // namespace fsd::agent
