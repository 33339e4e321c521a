// `fsdvln bench sim`: the simulator core's speed per shipped world — occupancy tree build
// (sim.octree_build_ms, sim.octree_mb), swept move check (sim.sweep_us), ray-cast depth
// (sim.depth_ms at 64x64 and 224x224, and 64x64 on two threads), clearance (sim.clearance_us)
// and steps per second without rendering (sim.steps_per_s). Medians over repeats.
//
// Worlds: worlds/examples/demo.json and worlds/examples/<style>.json where they exist (looked
// up under $FSDVLN_EXAMPLES, then ./worlds/examples and its parents, then the source tree); a
// style without a file is skipped. --quick: the demo world only, 3 repeats.
#include "bench/suite.h"
#include "core/random.h"
#include "sim/simulator.h"
#include "worlds/geometry.h"

namespace fsd::bench {
namespace {

// Random points where the UAV may be: inside the bounds, above the ground, clear of buildings.
std::vector<worlds::Vec3> freePoints(const sim::Simulator& s, std::size_t count,
                                     std::uint64_t seed) {
  Rng rng(seed);
  const auto& b = s.world().bounds;
  std::vector<worlds::Vec3> out;
  for (int tries = 0; out.size() < count && tries < 100000; ++tries) {
    const worlds::Vec3 p{b.min.x + rng.uniform() * (b.max.x - b.min.x),
                         b.min.y + rng.uniform() * (b.max.y - b.min.y), 2 + rng.uniform() * 58};
    if (!s.collisionWorld().overlap(p)) out.push_back(p);
  }
  return out;
}

std::vector<BenchParam> worldParams(const BenchWorld& w) {
  return {param("world", w.name),
          param("buildings", static_cast<long long>(w.world.buildings.size()))};
}

std::vector<BenchResult> benchSim(const BenchOptions& options) {
  const int repeats = options.repeatsOr(11);
  std::vector<BenchResult> results;
  for (const BenchWorld& w : exampleBenchWorlds({}, options.quick, "sim")) {
    const auto primitives = worlds::decompose(w.world);
    sim::Simulator simulator(w.world);
    auto params = worldParams(w);
    auto withParam = [&](BenchParam p) {
      auto ps = params;
      ps.push_back(std::move(p));
      return ps;
    };

    std::size_t bytes = 0;
    const auto build_ms = timeRepeats(repeats, [&] {
      const sim::OccupancyMap map(primitives);
      bytes = map.memoryBytes();
    });
    results.push_back({"sim.octree_build_ms", median(build_ms), "ms", repeats,
                       withParam(param("resolution", 1.0))});
    results.push_back({"sim.octree_mb", static_cast<double>(bytes) / 1e6, "MB", 1,
                       withParam(param("resolution", 1.0))});

    const auto points = freePoints(simulator, 1000, 7);
    if (points.empty()) continue;
    Rng rng(11);
    std::vector<worlds::Vec3> ends;
    for (const auto& p : points) {
      const double yaw = rng.uniform() * 2 * worlds::kPi;
      ends.push_back(p + worlds::Vec3{9 * std::cos(yaw), 9 * std::sin(yaw), 0});
    }
    int blocked = 0;
    const auto sweep_ms = timeRepeats(repeats, [&] {
      blocked = 0;
      for (std::size_t i = 0; i < points.size(); ++i) {
        blocked += !simulator.checkMove(points[i], ends[i]).free;
      }
    });
    results.push_back({"sim.sweep_us", median(sweep_ms) * 1000.0 / points.size(), "us", repeats,
                       withParam(param("move_m", 9.0))});

    for (int size : {64, 224}) {
      worlds::CameraConfig camera;
      camera.width = camera.height = size;
      const std::size_t images = size == 64 ? 50 : 10;
      const auto depth_ms = timeRepeats(repeats, [&] {
        for (std::size_t i = 0; i < images; ++i) {
          const worlds::Pose pose{points[i % points.size()], rng.uniform() * 2 * worlds::kPi};
          simulator.castDepthImage(pose, camera);
        }
      });
      auto depthParams =
          withParam(param("size", std::to_string(size) + "x" + std::to_string(size)));
      depthParams.push_back(param("threads", 1));
      results.push_back({"sim.depth_ms", median(depth_ms) / images, "ms", repeats, depthParams});
    }
    {
      // The same 64 x 64 images with rows split over two threads (OccupancyConfig::threads):
      // the image is identical; whether it is faster depends on what else the cores are doing.
      sim::OccupancyConfig two;
      two.resolution_m = simulator.config().occupancy.resolution_m;
      two.threads = 2;
      const sim::OccupancyMap map2(simulator.primitives(), two);
      worlds::CameraConfig camera;
      camera.width = camera.height = 64;
      const std::size_t images = 50;
      Rng rng2(11);
      const auto depth_ms = timeRepeats(repeats, [&] {
        for (std::size_t i = 0; i < images; ++i) {
          const worlds::Pose pose{points[i % points.size()], rng2.uniform() * 2 * worlds::kPi};
          map2.castDepthImage(pose, camera);
        }
      });
      auto depthParams = withParam(param("size", "64x64"));
      depthParams.push_back(param("threads", 2));
      results.push_back({"sim.depth_ms", median(depth_ms) / images, "ms", repeats, depthParams});
    }

    double sink = 0;
    const auto clearance_ms = timeRepeats(repeats, [&] {
      for (const auto& p : points) sink += simulator.clearance(p);
    });
    results.push_back(
        {"sim.clearance_us", median(clearance_ms) * 1000.0 / points.size(), "us", repeats, params});

    // Random flights from the free points: every step a swept move (or a turn) and a clearance.
    long long steps = 0;
    const auto steps_ms = timeRepeats(repeats, [&] {
      steps = 0;
      Rng actions(13);
      for (std::size_t i = 0; i < 100; ++i) {
        simulator.reset({points[i % points.size()], 0});
        while (!simulator.done()) {
          const auto a = sim::actionFromId(1 + static_cast<int>(actions.next() % 7));
          simulator.step(*a);
          ++steps;
        }
      }
    });
    results.push_back(
        {"sim.steps_per_s", steps / (median(steps_ms) / 1000.0), "steps/s", repeats, params});
    (void)sink;
  }
  return results;
}

}  // namespace

FSDVLN_BENCH_SUITE(20, "sim",
                   "Simulator core per shipped world: octree build, swept move, depth images, "
                   "clearance, steps per second",
                   benchSim);

}  // namespace fsd::bench
