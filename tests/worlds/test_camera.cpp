#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>

#include "core/error.h"
#include "worlds/camera.h"

using namespace fsd::worlds;

namespace {

CameraConfig level(int w = 224, int h = 224, double fov = 90) {
  CameraConfig c;
  c.width = w;
  c.height = h;
  c.fov_deg = fov;
  c.pitch_deg = 0;
  return c;
}

double uniform(std::mt19937_64& g, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(g() >> 11) * 0x1.0p-53);
}

// P * V * (x, y, z, 1), divided by w, in image coordinates.
Vec3 throughMatrices(const Camera& cam, const Pose& pose, Vec3 q, double n, double f) {
  const auto v = cam.viewMatrix(pose);
  const auto p = cam.projectionMatrix(n, f);
  const double in[4] = {q.x, q.y, q.z, 1};
  double eye[4] = {0, 0, 0, 0}, clip[4] = {0, 0, 0, 0};
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) eye[r] += v[c * 4 + r] * in[c];
  }
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) clip[r] += p[c * 4 + r] * eye[c];
  }
  const double ndcX = clip[0] / clip[3], ndcY = clip[1] / clip[3];
  return {(ndcX + 1) / 2 * cam.width(), (1 - ndcY) / 2 * cam.height(), -eye[2]};
}

}  // namespace

TEST_CASE("camera intrinsics follow the horizontal fov and the aspect ratio", "[camera]") {
  const Camera cam(level(320, 240, 90));
  CHECK(cam.fx() == Approx(160));
  CHECK(cam.fy() == Approx(160));
  CHECK(cam.cx() == Approx(160));
  CHECK(cam.cy() == Approx(120));
  CHECK(std::tan(degToRad(cam.verticalFovDeg()) / 2) == Approx(0.75));
  CHECK(Camera().config().pitch_deg == -10);
  CHECK(Camera().width() == 224);
  CHECK_THROWS_AS(Camera(level(0, 10)), fsd::Error);
  CHECK_THROWS_AS(Camera(level(10, 10, 180)), fsd::Error);
}

TEST_CASE("camera orientation: east-facing view puts north left and up high", "[camera]") {
  const Camera cam(level(200, 100));
  const Pose pose{{5, 5, 20}, 0};  // facing east (+x)
  const auto ahead = cam.project(pose, {15, 5, 20});
  REQUIRE(ahead);
  CHECK((*ahead).x == Approx(100));
  CHECK((*ahead).y == Approx(50));
  CHECK((*ahead).z == Approx(10));
  const auto north = cam.project(pose, {15, 8, 20});
  REQUIRE(north);
  CHECK(north->x < 100);  // left
  const auto above = cam.project(pose, {15, 5, 23});
  REQUIRE(above);
  CHECK(above->y < 50);                        // up is smaller v
  CHECK_FALSE(cam.project(pose, {0, 5, 20}));  // behind

  // Facing north, east is on the right.
  const auto east = cam.project({{0, 0, 0}, kPi / 2}, {2, 10, 0});
  REQUIRE(east);
  CHECK(east->x > 100);

  // Looking 10 degrees down puts the far horizon above the image centre by fy * tan(10 deg).
  CameraConfig down = level(200, 100);
  down.pitch_deg = -10;
  const Camera tilted(down);
  const auto horizon = tilted.project(pose, {1e6, 5, 20});
  REQUIRE(horizon);
  CHECK(horizon->y == Approx(50 - tilted.fy() * std::tan(degToRad(10))).epsilon(1e-4));
  CHECK(horizon->x == Approx(100));
  const auto axis = tilted.axes(pose);
  CHECK(axis.forward.z == Approx(-std::sin(degToRad(10))));
  CHECK(axis.up.z > 0);
  CHECK(axis.right.y == Approx(-1));
}

TEST_CASE("pixel rays have unit depth, make the fov angle and invert project", "[camera]") {
  const Camera cam(level(160, 120, 90));
  const Pose pose{{1, 2, 3}, degToRad(30)};
  const auto a = cam.axes(pose);
  // Centre of the middle pixel is not the principal point; the principal point's ray is the axis.
  const Vec3 axisRay = cam.imageRay(pose, cam.cx(), cam.cy());
  CHECK(norm(axisRay - a.forward) == Approx(0).margin(1e-12));
  // The left and right image borders (x = 0 and x = width) make the horizontal fov.
  const Vec3 left = cam.imageRay(pose, 0, 60), right = cam.imageRay(pose, 160, 60);
  CHECK(radToDeg(std::acos(dot(normalized(left), normalized(right)))) == Approx(90));
  const Vec3 topRay = cam.imageRay(pose, 80, 0), bottomRay = cam.imageRay(pose, 80, 120);
  CHECK(radToDeg(std::acos(dot(normalized(topRay), normalized(bottomRay)))) ==
        Approx(cam.verticalFovDeg()));
  // Corner pixels sit half a pixel inside the corners.
  const Vec3 corner = cam.pixelRay(pose, 0, 0);
  CHECK(dot(corner, a.forward) == Approx(1));
  CHECK(dot(corner, a.right) == Approx(-(80 - 0.5) / cam.fx()));
  CHECK(dot(corner, a.up) == Approx((60 - 0.5) / cam.fy()));

  std::mt19937_64 g(11);
  for (int i = 0; i < 200; ++i) {
    const int u = static_cast<int>(g() % 160), v = static_cast<int>(g() % 120);
    const double depth = uniform(g, 0.5, 100);
    const Vec3 world = pose.position + depth * cam.pixelRay(pose, u, v);
    const auto back = cam.project(pose, world);
    REQUIRE(back);
    CHECK(back->x == Approx(u + 0.5).margin(1e-9));
    CHECK(back->y == Approx(v + 0.5).margin(1e-9));
    CHECK(back->z == Approx(depth));
  }
}

TEST_CASE("the OpenGL matrices project like project()", "[camera]") {
  CameraConfig c = level(224, 160, 75);
  c.pitch_deg = -25;
  const Camera cam(c);
  const Pose pose{{120, -40, 35}, degToRad(-120)};
  std::mt19937_64 g(5);
  int checked = 0;
  for (int i = 0; i < 300; ++i) {
    const Vec3 q =
        pose.position + Vec3{uniform(g, -80, 80), uniform(g, -80, 80), uniform(g, -30, 30)};
    const auto expect = cam.project(pose, q);
    if (!expect || expect->z < 1) continue;
    const Vec3 got = throughMatrices(cam, pose, q, 0.1, 500);
    CHECK(got.x == Approx(expect->x).margin(2e-3));
    CHECK(got.y == Approx(expect->y).margin(2e-3));
    CHECK(got.z == Approx(expect->z).epsilon(1e-5));
    ++checked;
  }
  CHECK(checked > 50);
  // Near and far planes map to NDC depth -1 and +1.
  const auto p = cam.projectionMatrix(0.5, 200);
  auto ndcZ = [&](double d) { return (p[10] * -d + p[14]) / d; };
  CHECK(ndcZ(0.5) == Approx(-1).margin(1e-5));
  CHECK(ndcZ(200) == Approx(1).margin(1e-5));
}
