// `fsdvln bench render`: first-person rendering speed per shipped world — frames per second at
// 224x224 and 512x512 with the camera flying a loop through the city and every frame read back
// into a cv::Mat (render.fps), the same without read-back (render.draw_fps, to tell drawing
// from read-back), process CPU time per frame with read-back, all threads included
// (render.cpu_ms_per_frame: the cost whatever else runs on the machine), world upload
// (render.upload_ms) and mesh size (render.triangles). Every figure names the llvmpipe thread
// count (LP_NUM_THREADS) in its params.
//
// Worlds: --world FILE when given, else the shipped examples (exampleBenchWorlds). --quick: one
// world, 30 frames a repeat, 224x224 only.
#include <cmath>
#include <ctime>

#include "bench/suite.h"
#include "render/gl_context.h"
#include "render/scene_renderer.h"

namespace fsd::bench {
namespace {

std::vector<BenchResult> benchRender(const BenchOptions& options) {
  const std::vector<BenchWorld> list =
      exampleBenchWorlds(options.world_files, options.quick, "render");
  const int repeats = options.repeatsOr(7);
  const int frames = options.quick ? 30 : 300;
  const int threads = render::llvmpipeThreads();
  auto context = render::GlContext::create();

  std::vector<BenchResult> results;
  std::vector<int> sizes = {224, 512};
  if (options.quick) sizes.resize(1);
  for (const BenchWorld& bw : list) {
    std::vector<double> upload;
    for (int r = 0; r < (options.quick ? 1 : 3); ++r) {
      render::SceneRenderer probe(bw.world);
      upload.push_back(probe.uploadMs());
    }
    render::SceneRenderer renderer(bw.world);
    const auto common = [&] {
      return std::vector<BenchParam>{
          param("world", bw.name), param("buildings", static_cast<int>(bw.world.buildings.size())),
          param("lp_threads", threads)};
    };
    for (int size : sizes) {
      worlds::CameraConfig cc;
      cc.width = size;
      cc.height = size;
      const worlds::Camera camera(cc);
      cv::Mat rgb;
      renderer.render(camera, flightPose(bw.world.bounds, 0, frames), rgb);  // warm-up
      // Alternating the two measures spreads a changing machine load over both.
      std::vector<double> with_read, draw_only, cpu_ms;
      for (int r = 0; r < repeats; ++r) {
        const std::clock_t c0 = std::clock();
        for (double ms : timeRepeats(1, [&] {
               for (int i = 0; i < frames; ++i) {
                 renderer.render(camera, flightPose(bw.world.bounds, i, frames), rgb);
               }
             })) {
          with_read.push_back(1000.0 * frames / ms);
        }
        // Process CPU time, every llvmpipe thread included: the cost of a frame whatever else
        // the machine is doing (wall-clock figures drop when other jobs share the cores).
        cpu_ms.push_back(1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC / frames);
        for (double ms : timeRepeats(1, [&] {
               for (int i = 0; i < frames; ++i) {
                 renderer.drawOnly(camera, flightPose(bw.world.bounds, i, frames));
               }
             })) {
          draw_only.push_back(1000.0 * frames / ms);
        }
      }
      auto params = common();
      params.push_back(param("size", std::vector<long long>{size, size}));
      params.push_back(param("frames", frames));
      results.push_back({"render.fps", median(with_read), "frames/s", repeats, params});
      results.push_back({"render.draw_fps", median(draw_only), "frames/s", repeats, params});
      results.push_back({"render.cpu_ms_per_frame", median(cpu_ms), "ms", repeats, params});
    }
    results.push_back(
        {"render.upload_ms", median(upload), "ms", static_cast<int>(upload.size()), common()});
    results.push_back({"render.triangles", static_cast<double>(renderer.triangleCount()),
                       "triangles", 1, common()});
  }
  return results;
}

}  // namespace

FSDVLN_BENCH_SUITE(30, "render",
                   "First-person rendering per shipped world: frames/s at 224x224 and 512x512 "
                   "with read-back, upload time, triangles (llvmpipe threads: LP_NUM_THREADS)",
                   benchRender, true);

}  // namespace fsd::bench
