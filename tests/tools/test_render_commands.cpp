// End-to-end: `fsdvln world render` and `fsdvln world map` on the shipped demo world.
#include <catch2/catch.hpp>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "run_command.h"

namespace fs = std::filesystem;
using fsd::test::exampleWorld;
using fsd::test::runFsdvln;
using fsd::test::TempDir;

TEST_CASE("world render writes the frame and its depth as PNG", "[gl]") {
  const TempDir dir("render");
  const fs::path out = dir / "frame.png", depth = dir / "depth.png", mm = dir / "mm.png";
  const auto r = runFsdvln("world render --world '" + exampleWorld("demo") +
                           "' --pose 0,-60,20,90 --size 160x120 --out '" + out.string() +
                           "' --depth '" + depth.string() + "' --depth-mm '" + mm.string() + "'");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const cv::Mat frame = cv::imread(out.string(), cv::IMREAD_UNCHANGED);
  CHECK(frame.cols == 160);
  CHECK(frame.rows == 120);
  CHECK(frame.type() == CV_8UC3);
  // BGR on disk: the sky at the top is blue, so its first channel beats its last.
  const cv::Vec3b sky = frame.at<cv::Vec3b>(2, 80);
  CHECK(sky[0] > sky[2] + 20);
  const cv::Mat millimetres = cv::imread(mm.string(), cv::IMREAD_UNCHANGED);
  CHECK(millimetres.type() == CV_16UC1);
  // The sky reads max_range (100 m), past what 16-bit millimetres hold: clamped to 65535.
  CHECK(millimetres.at<std::uint16_t>(2, 80) == 65535);
  CHECK(millimetres.at<std::uint16_t>(119, 80) < 30000);  // the ground just ahead
  CHECK(fs::exists(depth));
  // The three images were written under temporary names and renamed: none is left.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    INFO(e.path());
    CHECK(e.path().filename().string()[0] != '.');
    ++files;
  }
  CHECK(files == 3);
}

TEST_CASE("world render refuses bad poses and sizes with one line and writes nothing", "[gl]") {
  const TempDir dir("render-bad");
  const fs::path out = dir / "bad.png";
  const std::string world = " --world '" + exampleWorld("demo") + "'";
  auto r = runFsdvln("world render" + world + " --pose 0,0,20 --out '" + out.string() + "'");
  CHECK(r.exit_code != 0);
  CHECK(r.err.find("--pose: expected x,y,z,yaw_deg") != std::string::npos);
  r = runFsdvln("world render" + world + " --pose 0,0,20,0 --size 10x --out '" + out.string() +
                "'");
  CHECK(r.exit_code != 0);
  CHECK(r.err.find("--size") != std::string::npos);
  r = runFsdvln("world render" + world + " --pose 0,0,20,0 --fov 200 --out '" + out.string() + "'");
  CHECK(r.exit_code != 0);
  CHECK(r.err.find("fov") != std::string::npos);
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("world map writes the map as PNG at the asked size", "[render]") {
  const TempDir dir("map");
  const fs::path out = dir / "map.png";
  const auto r = runFsdvln("world map --world '" + exampleWorld("demo") + "' --size 300 --out '" +
                           out.string() + "'");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const cv::Mat map = cv::imread(out.string(), cv::IMREAD_UNCHANGED);
  CHECK(std::max(map.cols, map.rows) == 300);
  CHECK(map.type() == CV_8UC3);
}
