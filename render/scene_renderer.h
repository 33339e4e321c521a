// First-person frames of a world: uploads the world's mesh (render/scene_mesh.h) to the GPU once,
// then draws it through the worlds/ camera — buildings lit by a sun and the sky, windows drawn by
// the fragment shader, streets on the ground, a sky gradient, optional distance fog — out to the
// world's bounds, and reads back an RGB frame the right way up and, on request, GL depth in
// metres along the optical axis (DESIGN.md camera conventions).
//
// A SceneRenderer uses the GL context current on the thread that constructs it (render/
// gl_context.h) and must be used and destroyed on that thread, with that context current.
#pragma once

#include <memory>
#include <opencv2/core.hpp>

#include "render/scene_mesh.h"
#include "worlds/camera.h"
#include "worlds/world.h"

namespace fsd::render {

struct SceneRendererConfig {
  MeshConfig mesh;
  double near_m = 0.1;
  // Fog: visibility exp(-(d / fog_distance_m)^2) towards the horizon haze; 0 turns it off.
  double fog_distance_m = 900;
  // Sun direction (towards the sun): from the south-east-ish and high, so that the four walls
  // of a box get four different shades.
  worlds::Vec3 sun{0.45, -0.6, 0.66};
  // Cull chunks outside the view frustum (never changes the picture, only the speed).
  bool cull = true;
};

// One rendered frame: the RGB image always, depth when asked for.
struct Frame {
  cv::Mat rgb;    // CV_8UC3, RGB, row 0 at the top
  cv::Mat depth;  // CV_32F metres along the optical axis, max_range where nothing is nearer
};

class SceneRenderer {
 public:
  // Builds and uploads the mesh; throws fsd::Error when no GL context is current or a shader
  // does not compile.
  explicit SceneRenderer(const worlds::World& world, const SceneRendererConfig& config = {});
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // Draws the view of `camera` from `pose` into `rgb` (and `depth` when not null), reusing
  // their buffers when the size is unchanged. `rgb` becomes CV_8UC3 RGB, `depth` CV_32F.
  void render(const worlds::Camera& camera, const worlds::Pose& pose, cv::Mat& rgb,
              cv::Mat* depth = nullptr);
  Frame render(const worlds::Camera& camera, const worlds::Pose& pose, bool with_depth = false);

  // Draws without reading anything back (glFinish waits for the picture): for benchmarks
  // that want to tell drawing from read-back.
  void drawOnly(const worlds::Camera& camera, const worlds::Pose& pose);

  std::size_t triangleCount() const;
  double uploadMs() const;      // building and uploading the mesh, at construction
  int lastChunksDrawn() const;  // building chunks that survived culling in the last frame
  int chunkCount() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// GL depth in [0, 1] -> metres along the optical axis, for a projection with planes near_m
// and far_m: z = 2nf / (f + n - (2d - 1)(f - n)). d = 1 (nothing drawn) gives infinity.
double depthFromGl(double d, double near_m, double far_m);

}  // namespace fsd::render
