#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "agent/runtime/environment.h"
#include "agent/runtime/fly_session.h"
#include "agent/runtime/play.h"
#include "agent/runtime/scenario.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "render/gl_context.h"
#include "render/scene_renderer.h"
#include "sim/metrics.h"
#include "support/support.h"
#include "worlds/world_json.h"

using namespace fsd;
using namespace fsd::agent;
namespace fs = std::filesystem;

namespace {

using fsd::test::sourcePath;
using TempDir = fsd::test::TempDir;

PlayReport play(const std::string& scenario, const fs::path& out) {
  PlayOptions o;
  o.out_dir = out.string();
  return playScenario(loadScenario(sourcePath(scenario)), o);
}

}  // namespace

TEST_CASE("every shipped scenario plays into a complete dump, twice the same bytes", "[gl][play]") {
  for (const char* name :
       {"demo", "downtown", "industrial", "park", "village", "harbor", "figure4", "collision"}) {
    INFO(name);
    const std::string scenario = std::string("scenarios/") + name + ".json";
    TempDir a(name, false), b(name, false);
    const PlayReport ra = play(scenario, a.path());
    play(scenario, b.path());
    const auto fa = fsd::test::folderFiles(a.path()), fb = fsd::test::folderFiles(b.path());
    CHECK(fa == fb);
    const int steps = ra.steps;
    for (int i = 0; i <= steps; ++i) {
      char n[16];
      std::snprintf(n, sizeof n, "%04d.png", i);
      CHECK(fa.count(std::string("frames/") + n) == 1);
      CHECK(fa.count(std::string("depth/") + n) == 1);
      CHECK(fa.count(std::string("depth_mm/") + n) == 1);
    }
    CHECK(fa.count("trajectory.json") == 1);
    CHECK(fa.count("topdown.png") == 1);
    CHECK(fa.count("montage.png") == 1);
    const bool collision = std::string(name) == "collision";
    CHECK(fa.count("metrics.json") == (collision ? 0u : 1u));
    if (!collision) {
      CHECK(ra.reason == sim::EndReason::Stop);
      REQUIRE(ra.metrics);
      CHECK(ra.metrics->success);
      // What play reports is what the dump holds: the metrics are computed once.
      CHECK(json::parse(fa.at("metrics.json"), "metrics.json").dump() ==
            sim::metricsJson(*ra.metrics));
    }
  }
}

TEST_CASE("the collision scenario stops at the contact and names what it hit", "[gl][play]") {
  TempDir out("collision", false);
  const PlayReport r = play("scenarios/collision.json", out.path());
  CHECK(r.reason == sim::EndReason::Collision);
  REQUIRE(r.contact);
  CHECK(r.contact->building == "c01");
  CHECK(r.summary.find("collision with c01 (the tall red cylindrical tower)") != std::string::npos);
  // The UAV stops short of the tower's surface (x = 19 on its axis line), never inside.
  CHECK(r.contact->point.x == Approx(19).margin(0.05));
  CHECK(r.steps < 6);
}

TEST_CASE("an existing dump is refused unless forced, and a failed play leaves nothing",
          "[gl][play]") {
  TempDir out("exists");
  { std::ofstream(out.path() / "keep.txt") << "mine"; }
  CHECK_THROWS_AS(play("scenarios/collision.json", out.path()), Error);
  PlayOptions o;
  o.out_dir = out.path().string();
  o.force = true;
  // --force replaces run dumps only: a folder of other files is never wiped.
  CHECK_THROWS_AS(playScenario(loadScenario(sourcePath("scenarios/collision.json")), o), Error);
  CHECK(fs::exists(out.path() / "keep.txt"));
  fs::remove(out.path() / "keep.txt");
  play("scenarios/collision.json", out.path());
  // Nor a file in a dump that a dump does not write.
  { std::ofstream(out.path() / "notes.txt") << "mine"; }
  CHECK_THROWS_AS(playScenario(loadScenario(sourcePath("scenarios/collision.json")), o), Error);
  CHECK(fs::exists(out.path() / "notes.txt"));
  fs::remove(out.path() / "notes.txt");
  playScenario(loadScenario(sourcePath("scenarios/collision.json")), o);
  CHECK(fs::exists(out.path() / "trajectory.json"));

  TempDir bad("bad", false);
  const Scenario s = parseScenario(R"({"schema": "fsdvln.scenario/1", "world": "missing.json",
      "start": {"position": [0, 0, 10]}, "script": ["stop"]})",
                                   (bad.path().parent_path() / "s.json").string());
  o.out_dir = bad.path().string();
  o.force = false;
  CHECK_THROWS_AS(playScenario(s, o), Error);
  CHECK_FALSE(fs::exists(bad.path()));
  for (const auto& e : fs::directory_iterator(bad.path().parent_path())) {
    CHECK(e.path().filename().string().find(bad.path().filename().string() + ".partial") ==
          std::string::npos);
  }
}

TEST_CASE("a flight piped through fly and saved replays under play to the same trajectory",
          "[gl][play][fly]") {
  TempDir dir("fly");
  FlyConfig cfg;
  cfg.world_file = sourcePath("worlds/examples/demo.json");
  cfg.start = {{0, -110, 2}, 90};
  cfg.out_dir = (dir.path() / "pictures").string();
  FlySession session(worlds::loadWorld(cfg.world_file), cfg);
  const std::string scenario = (dir.path() / "flight.json").string();
  std::istringstream in("r\nr\nr\nW\nW\nbogus\nundo\nW\na\nw\nstatus\nsnap\ndepth\nmap\nsave " +
                        scenario + "\nquit\n");
  std::ostringstream out;
  CHECK(session.run(in, out) == 0);
  const std::string text = out.str();
  CHECK(text.find("error: unknown command 'bogus' (type help)") != std::string::npos);
  CHECK(text.find("undid forward_9") != std::string::npos);
  CHECK(fs::exists(dir.path() / "pictures" / "snap_0007.png"));
  CHECK(fs::exists(dir.path() / "pictures" / "depth_0007.png"));
  CHECK(fs::exists(dir.path() / "pictures" / "map_0007.png"));
  REQUIRE(fs::exists(scenario));

  PlayOptions o;
  o.out_dir = (dir.path() / "replay").string();
  playScenario(loadScenario(scenario), o);
  const std::string traj = readTextFile((dir.path() / "replay" / "trajectory.json").string());
  // The flight's last pose (after 3 ascents, 2 x 9 m, a left turn and 3 m) is where play ends.
  CHECK(traj.find("\"position\":[-1.5,-89.401924,11.0]") != std::string::npos);
  CHECK(session.actions().size() == 7);
}

TEST_CASE(
    "GL depth and ray-cast depth agree within a voxel where both hit, in every example "
    "world",
    "[gl][integration]") {
  auto context = render::GlContext::create();
  for (const char* name : {"demo", "downtown", "industrial", "park", "village", "harbor"}) {
    INFO(name);
    const worlds::World world =
        worlds::loadWorld(sourcePath(std::string("worlds/examples/") + name + ".json"));
    EnvironmentConfig cfg;
    cfg.camera.width = 64;
    cfg.camera.height = 64;
    sim::Simulator simulator(world, cfg.sim);
    render::SceneRenderer renderer(world);
    const worlds::Camera camera(cfg.camera);
    int both = 0, agree = 0;
    const sim::FilePose start = defaultFlyStart(world);
    for (int k = 0; k < 4; ++k) {
      worlds::Pose pose;
      pose.position = start.position;
      pose.position.z = 20 + 5 * k;
      pose.yaw = worlds::degToRad(start.yaw_deg + 90 * k);
      const render::Frame frame = renderer.render(camera, pose, true);
      const sim::DepthImage ray = simulator.castDepthImage(pose, cfg.camera);
      const double maxRange = cfg.camera.max_range;
      for (int v = 0; v < 64; ++v) {
        for (int u = 0; u < 64; ++u) {
          const double g = frame.depth.at<float>(v, u);
          const double r = ray.at(u, v);
          if (g >= maxRange - 1e-3 || r >= maxRange - 1e-3) continue;
          ++both;
          agree += std::abs(g - r) <= simulator.config().occupancy.resolution_m ? 1 : 0;
        }
      }
    }
    REQUIRE(both > 1000);
    CHECK(double(agree) / both >= 0.95);
  }
}

TEST_CASE("play with --video writes an MP4 with one frame per step", "[gl][play]") {
  TempDir out("video", false);
  PlayOptions o;
  o.out_dir = out.path().string();
  o.video = true;
  const PlayReport r = playScenario(loadScenario(sourcePath("scenarios/collision.json")), o);
  const fs::path video = out.path() / "video.mp4";
  REQUIRE(fs::exists(video));
  cv::VideoCapture cap(video.string());
  REQUIRE(cap.isOpened());
  int frames = 0;
  cv::Mat f;
  while (cap.read(f)) {
    CHECK(f.cols == 224);
    ++frames;
  }
  CHECK(frames == r.steps + 1);
}

TEST_CASE("the oracle named as the policy beside an episode plays it back like the episode alone",
          "[gl][play]") {
  TempDir out("oracle-policy", false);
  const Scenario s = parseScenario(R"({"schema": "fsdvln.scenario/1", "policy": "oracle",
      "episode": {"file": "figure4.jsonl"}, "dump": {"frames": false, "depth": false}})",
                                   sourcePath("scenarios/s.json"));
  PlayOptions o;
  o.out_dir = out.str();
  const PlayReport r = playScenario(s, o);
  CHECK(r.reason == sim::EndReason::Stop);
  REQUIRE(r.metrics);
  CHECK(r.metrics->success);
  CHECK_FALSE(fs::exists(out.path() / "timing.jsonl"));
}
