// `fsdvln bench render`: first-person rendering speed per shipped world — frames per second at
// 224x224 and 512x512 with the camera flying a loop through the city and every frame read back
// into a cv::Mat (render.fps), the same without read-back (render.draw_fps, to tell drawing
// from read-back), process CPU time per frame with read-back, all threads included
// (render.cpu_ms_per_frame: the cost whatever else runs on the machine), world upload
// (render.upload_ms) and mesh size (render.triangles). Every figure names the llvmpipe thread
// count (LP_NUM_THREADS) in its params.
#pragma once

#include <string>
#include <vector>

#include "agent/bench.h"

namespace fsd::agent {

// Worlds: `world_files` when given, else worlds/examples/demo.json and worlds/examples/
// <style>.json where they exist (looked up under $FSDVLN_EXAMPLES, then ./worlds/examples and
// its parents). --quick: one world, 30 frames a repeat, 224x224 only.
std::vector<BenchResult> benchRender(const BenchOptions& options,
                                     const std::vector<std::string>& world_files = {});

}  // namespace fsd::agent
