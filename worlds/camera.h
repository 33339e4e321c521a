// The one pinhole camera of DESIGN.md, used by the renderer and the depth ray-caster alike: at
// the UAV centre, looking along the heading, pitched (negative looks down), horizontal FOV,
// vertical FOV from the aspect ratio, pixel (u, v) sampled at its centre (u + 0.5, v + 0.5),
// v downwards. Depth is along the optical axis.
#pragma once

#include <array>
#include <optional>

#include "worlds/vec.h"

namespace fsd::worlds {

// Where the UAV is: position in metres, yaw in radians counter-clockwise from +x.
struct Pose {
  Vec3 position;
  double yaw = 0;
};

struct CameraConfig {
  int width = 224;
  int height = 224;
  double fov_deg = 90;     // horizontal
  double pitch_deg = -10;  // negative looks down
  double max_range = 100;  // depth: nothing within this distance along the axis reads this
};

// Intrinsics: fx = (width / 2) / tan(fov / 2), fy = fx (square pixels), principal point at the
// image centre (width / 2, height / 2); so tan(vfov / 2) = tan(fov / 2) * height / width.
// Axes for yaw y and pitch p: forward = (cos p cos y, cos p sin y, sin p), right = (sin y,
// -cos y, 0), up = right x forward. Image x grows to the right, y downwards.
class Camera {
 public:
  // Throws fsd::Error for a size <= 0, fov_deg outside (0, 180), pitch_deg outside [-90, 90]
  // or max_range <= 0.
  explicit Camera(const CameraConfig& config = {});

  const CameraConfig& config() const { return config_; }
  int width() const { return config_.width; }
  int height() const { return config_.height; }
  // Focal lengths and principal point in pixels.
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  double verticalFovDeg() const;

  // The camera's axes in the world for a pose: forward (the optical axis), right, up.
  struct Axes {
    Vec3 forward, right, up;
  };
  Axes axes(const Pose& pose) const;

  // The ray through the centre of pixel (u, v), scaled so that its component along the
  // optical axis is 1: origin + d * ray is the point at depth d.
  Vec3 pixelRay(const Pose& pose, int u, int v) const;
  // The same for continuous image coordinates (pixel centres at i + 0.5).
  Vec3 imageRay(const Pose& pose, double x, double y) const;
  // Image coordinates (x, y) and depth along the axis of a world point; nullopt when the point
  // is not in front of the camera.
  std::optional<Vec3> project(const Pose& pose, Vec3 world) const;

  // OpenGL matrices, column-major (element [col * 4 + row]): world -> eye (x right, y up,
  // looking down -z) and eye -> clip, such that P * V * world, divided by w, maps to image
  // coordinates by x = (ndc_x + 1) / 2 * width, y = (1 - ndc_y) / 2 * height, as project()
  // does (row 0 of a glReadPixels read-back is the image's bottom row).
  std::array<float, 16> viewMatrix(const Pose& pose) const;
  std::array<float, 16> projectionMatrix(double near_m, double far_m) const;

 private:
  CameraConfig config_;
  double fx_, fy_, cx_, cy_;
};

}  // namespace fsd::worlds
