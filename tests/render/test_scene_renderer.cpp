// First-person frames through OSMesa: what a user of the renderer would notice. Tagged [gl]
// (CTest label gl); they need no display.
#include <catch2/catch.hpp>
#include <thread>

#include "core/error.h"
#include "render/gl_context.h"
#include "render/scene_renderer.h"
#include "worlds/geometry.h"
#include "worlds/world_json.h"

using namespace fsd;

namespace {

worlds::World worldOf(const std::string& buildings) {
  return worlds::parseWorld(R"({"schema": "fsdvln.world/1", "buildings": [)" + buildings + "]}",
                            "test.json");
}

const char* kRedBoxAhead =
    R"({"id": "r", "shape": "box", "center": [30, 0], "size": [10, 10], "height": 20,)"
    R"( "color": "red"})";

worlds::Camera cameraOf(double pitch_deg, int w = 96, int h = 96) {
  worlds::CameraConfig c;
  c.width = w;
  c.height = h;
  c.pitch_deg = pitch_deg;
  return worlds::Camera(c);
}

bool isRed(const cv::Vec3b& p) {
  return p[0] > 60 && p[0] > 2 * p[1] && p[0] > 2 * p[2];
}
bool isSky(const cv::Vec3b& p) {
  return p[2] > p[0] + 20 && p[2] >= p[1];
}

int countRed(const cv::Mat& rgb, int col0, int col1) {
  int n = 0;
  for (int r = 0; r < rgb.rows; ++r)
    for (int c = col0; c < col1; ++c) n += isRed(rgb.at<cv::Vec3b>(r, c));
  return n;
}

int countSky(const cv::Mat& rgb) {
  int n = 0;
  for (int r = 0; r < rgb.rows; ++r)
    for (int c = 0; c < rgb.cols; ++c) n += isSky(rgb.at<cv::Vec3b>(r, c));
  return n;
}

}  // namespace

TEST_CASE("the GL context reports its renderer (OSMesa linked alone)", "[gl]") {
  auto context = render::GlContext::create();
  // An empty string means GL calls went through GLVND (libGL linked before libOSMesa).
  CHECK_FALSE(context->rendererString().empty());
  CHECK_FALSE(context->versionString().empty());
  CHECK(context->backend() == "osmesa");
}

TEST_CASE("a red box ahead fills the centre with red, the sky is at the top", "[gl]") {
  auto context = render::GlContext::create();
  render::SceneRenderer renderer(worldOf(kRedBoxAhead));
  const auto camera = cameraOf(0);
  const render::Frame f = renderer.render(camera, {{0, 0, 10}, 0});
  REQUIRE(f.rgb.type() == CV_8UC3);
  REQUIRE(f.rgb.cols == 96);
  REQUIRE(f.rgb.rows == 96);
  CHECK(isRed(f.rgb.at<cv::Vec3b>(48, 48)));
  // The box rises 10 m above the eye at 25 m: its top edge is in the upper half, sky above.
  CHECK(isSky(f.rgb.at<cv::Vec3b>(1, 48)));
  CHECK(isSky(f.rgb.at<cv::Vec3b>(1, 2)));
  // The ground is below, and it is not sky.
  CHECK_FALSE(isSky(f.rgb.at<cv::Vec3b>(94, 2)));
  CHECK_FALSE(isRed(f.rgb.at<cv::Vec3b>(94, 2)));
}

TEST_CASE("a building to the left appears in the left half of the frame", "[gl]") {
  auto context = render::GlContext::create();
  // Looking along +x, +y is to the left.
  render::SceneRenderer renderer(worldOf(
      R"({"id": "r", "shape": "cylinder", "center": [40, 25], "size": [8, 8], "height": 30,)"
      R"( "color": "red"})"));
  const render::Frame f = renderer.render(cameraOf(0), {{0, 0, 10}, 0});
  const int left = countRed(f.rgb, 0, 48), right = countRed(f.rgb, 48, 96);
  CHECK(left > 50);
  CHECK(right == 0);

  // Turned to face it (yaw towards +y), it moves to the centre.
  const render::Frame g = renderer.render(cameraOf(0), {{0, 0, 10}, std::atan2(25.0, 40.0)});
  CHECK(isRed(g.rgb.at<cv::Vec3b>(48, 48)));
}

TEST_CASE("pitching down shows more ground and less sky", "[gl]") {
  auto context = render::GlContext::create();
  render::SceneRenderer renderer(worldOf(kRedBoxAhead));
  const worlds::Pose pose{{0, 0, 30}, worlds::degToRad(180)};  // facing away from the box
  const int level = countSky(renderer.render(cameraOf(0), pose).rgb);
  const int down = countSky(renderer.render(cameraOf(-30), pose).rgb);
  const int straight_down = countSky(renderer.render(cameraOf(-90), pose).rgb);
  CHECK(level > 96 * 96 / 3);
  CHECK(down < level / 2);
  CHECK(straight_down == 0);
}

TEST_CASE("GL depth is the analytic distance along the optical axis", "[gl]") {
  auto context = render::GlContext::create();
  const worlds::World world = worldOf(kRedBoxAhead);
  render::SceneRenderer renderer(world);
  const auto primitives = worlds::decompose(world);

  SECTION("the box face ahead") {
    const auto camera = cameraOf(0);
    const worlds::Pose pose{{0, 0, 10}, 0};
    const render::Frame f = renderer.render(camera, pose, true);
    REQUIRE(f.depth.type() == CV_32F);
    for (auto [u, v] : {std::pair{48, 48}, std::pair{40, 56}, std::pair{57, 41}}) {
      const worlds::Vec3 ray = camera.pixelRay(pose, u, v);
      const auto t = worlds::intersectRay(primitives[0], pose.position, ray, 1000);
      REQUIRE(t);
      CHECK(f.depth.at<float>(v, u) == Approx(*t).epsilon(2e-3));
    }
    // Nothing within max_range above the horizon reads max_range.
    CHECK(f.depth.at<float>(0, 0) == Approx(camera.config().max_range));
  }
  SECTION("the ground below, pitched down") {
    const auto camera = cameraOf(-40);
    const worlds::Pose pose{{0, 0, 12}, worlds::degToRad(90)};
    const render::Frame f = renderer.render(camera, pose, true);
    for (auto [u, v] : {std::pair{48, 48}, std::pair{10, 90}}) {
      const worlds::Vec3 ray = camera.pixelRay(pose, u, v);
      const double t = -pose.position.z / ray.z;  // the plane z = 0
      CHECK(f.depth.at<float>(v, u) == Approx(t).epsilon(2e-3));
    }
  }
}

TEST_CASE("GL depth conversion follows the projection's formula", "[render]") {
  CHECK(render::depthFromGl(0.0, 0.1, 1000) == Approx(0.1));
  CHECK(render::depthFromGl(0.5, 0.5, 100) == Approx(2 * 0.5 * 100 / (100.5)));
  CHECK(std::isinf(render::depthFromGl(1.0, 0.1, 1000)));
}

TEST_CASE("the same pose renders the same bytes, twice and with a second renderer", "[gl]") {
  auto context = render::GlContext::create();
  const worlds::World world = worldOf(
      std::string(kRedBoxAhead) + "," +
      R"({"id": "g", "shape": "tiered", "center": [30, 30], "size": [16, 16], "height": 50,)"
      R"( "color": "grey", "windows": "grid"})");
  render::SceneRenderer a(world), b(world);
  const auto camera = cameraOf(-10, 128, 80);
  const worlds::Pose pose{{-10, 5, 20}, worlds::degToRad(20)};
  const cv::Mat first = a.render(camera, pose).rgb.clone();
  const cv::Mat second = a.render(camera, pose).rgb;
  const cv::Mat other = b.render(camera, pose).rgb;
  CHECK(cv::norm(first, second, cv::NORM_INF) == 0);
  CHECK(cv::norm(first, other, cv::NORM_INF) == 0);
}

TEST_CASE("two threads with their own contexts render without interfering", "[gl]") {
  const worlds::World red = worldOf(kRedBoxAhead);
  const worlds::World blue =
      worldOf(R"({"id": "b", "shape": "box", "center": [30, 0], "size": [10, 10], "height": 40,)"
              R"( "color": "blue", "windows": "glass"})");
  const auto camera = cameraOf(0, 64, 64);
  auto poseAt = [](int i) { return worlds::Pose{{0, 0, 10.0 + 0.2 * i}, 0.01 * i}; };

  // References, one after the other on this thread.
  std::vector<cv::Mat> want_red, want_blue;
  {
    auto context = render::GlContext::create();
    render::SceneRenderer r(red), b(blue);
    for (int i = 0; i < 12; ++i) {
      want_red.push_back(r.render(camera, poseAt(i)).rgb.clone());
      want_blue.push_back(b.render(camera, poseAt(i)).rgb.clone());
    }
  }
  auto run = [&](const worlds::World& world, std::vector<cv::Mat>& out) {
    auto context = render::GlContext::create();
    render::SceneRenderer renderer(world);
    for (int i = 0; i < 12; ++i) out.push_back(renderer.render(camera, poseAt(i)).rgb.clone());
  };
  std::vector<cv::Mat> got_red, got_blue;
  std::thread t1(run, std::cref(red), std::ref(got_red));
  std::thread t2(run, std::cref(blue), std::ref(got_blue));
  t1.join();
  t2.join();
  REQUIRE(got_red.size() == 12);
  REQUIRE(got_blue.size() == 12);
  for (int i = 0; i < 12; ++i) {
    CHECK(cv::norm(got_red[i], want_red[i], cv::NORM_INF) == 0);
    CHECK(cv::norm(got_blue[i], want_blue[i], cv::NORM_INF) == 0);
  }
  CHECK(isRed(got_red[0].at<cv::Vec3b>(32, 32)));
  CHECK_FALSE(isRed(got_blue[0].at<cv::Vec3b>(32, 32)));
}

TEST_CASE("without a current context the renderer says so", "[gl]") {
  // A fresh thread has no context current.
  std::string message;
  std::thread t([&] {
    try {
      render::SceneRenderer renderer(worldOf(kRedBoxAhead));
    } catch (const Error& e) {
      message = e.what();
    }
  });
  t.join();
  CHECK(message.find("no GL context") != std::string::npos);
}
