#include "worlds/camera.h"

#include <cmath>
#include <string>

#include "core/error.h"

namespace fsd::worlds {
namespace {

std::string num(double v) {
  std::string s = std::to_string(v);
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

void checkConfig(const CameraConfig& c) {
  if (c.width <= 0 || c.height <= 0) {
    throw Error("camera: expected a positive image size, got " + std::to_string(c.width) + "x" +
                std::to_string(c.height));
  }
  if (!(c.fov_deg > 0 && c.fov_deg < 180)) {
    throw Error("camera: fov_deg: expected a number in (0, 180), got " + num(c.fov_deg));
  }
  if (!(c.pitch_deg >= -90 && c.pitch_deg <= 90)) {
    throw Error("camera: pitch_deg: expected a number in [-90, 90], got " + num(c.pitch_deg));
  }
  if (!(c.max_range > 0)) {
    throw Error("camera: max_range: expected a positive number, got " + num(c.max_range));
  }
}

}  // namespace

Camera::Camera(const CameraConfig& config) : config_(config) {
  checkConfig(config_);
  fx_ = (config_.width / 2.0) / std::tan(degToRad(config_.fov_deg) / 2);
  fy_ = fx_;  // square pixels
  cx_ = config_.width / 2.0;
  cy_ = config_.height / 2.0;
}

double Camera::verticalFovDeg() const {
  return radToDeg(2 * std::atan(cy_ / fy_));
}

Camera::Axes Camera::axes(const Pose& pose) const {
  const double cy = std::cos(pose.yaw), sy = std::sin(pose.yaw);
  const double pitch = degToRad(config_.pitch_deg);
  const double cp = std::cos(pitch), sp = std::sin(pitch);
  Axes a;
  a.forward = {cp * cy, cp * sy, sp};
  a.right = {sy, -cy, 0};
  a.up = {-sp * cy, -sp * sy, cp};
  return a;
}

Vec3 Camera::imageRay(const Pose& pose, double x, double y) const {
  const Axes a = axes(pose);
  return a.forward + ((x - cx_) / fx_) * a.right - ((y - cy_) / fy_) * a.up;
}

Vec3 Camera::pixelRay(const Pose& pose, int u, int v) const {
  return imageRay(pose, u + 0.5, v + 0.5);
}

std::optional<Vec3> Camera::project(const Pose& pose, Vec3 world) const {
  const Axes a = axes(pose);
  const Vec3 d = world - pose.position;
  const double depth = dot(d, a.forward);
  if (!(depth > 0)) return std::nullopt;
  return Vec3{cx_ + fx_ * dot(d, a.right) / depth, cy_ - fy_ * dot(d, a.up) / depth, depth};
}

std::array<float, 16> Camera::viewMatrix(const Pose& pose) const {
  const Axes a = axes(pose);
  // Eye axes: x = right, y = up, z = -forward. Rows of the rotation, then -R * position.
  const Vec3 rows[3] = {a.right, a.up, -a.forward};
  std::array<float, 16> m{};
  for (int r = 0; r < 3; ++r) {
    m[0 * 4 + r] = static_cast<float>(rows[r].x);
    m[1 * 4 + r] = static_cast<float>(rows[r].y);
    m[2 * 4 + r] = static_cast<float>(rows[r].z);
    m[3 * 4 + r] = static_cast<float>(-dot(rows[r], pose.position));
  }
  m[15] = 1;
  return m;
}

std::array<float, 16> Camera::projectionMatrix(double near_m, double far_m) const {
  const double n = near_m, f = far_m;
  std::array<float, 16> m{};
  // The principal point is the image centre, so the frustum is symmetric.
  m[0] = static_cast<float>(2 * fx_ / config_.width);
  m[5] = static_cast<float>(2 * fy_ / config_.height);
  m[10] = static_cast<float>(-(f + n) / (f - n));
  m[11] = -1;
  m[14] = static_cast<float>(-2 * f * n / (f - n));
  return m;
}

}  // namespace fsd::worlds
