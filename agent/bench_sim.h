// `fsdvln bench sim`: the simulator core's speed per shipped world — occupancy tree build
// (sim.octree_build_ms, sim.octree_mb), swept move check (sim.sweep_us), ray-cast depth
// (sim.depth_ms at 64x64 and 224x224), clearance (sim.clearance_us) and steps per second without
// rendering (sim.steps_per_s). Medians over repeats.
#pragma once

#include <vector>

#include "agent/bench.h"

namespace fsd::agent {

// Worlds: worlds/examples/demo.json and worlds/examples/<style>.json where they exist (looked
// up under $FSDVLN_EXAMPLES, then ./worlds/examples); a style without a file is generated
// (seed 1, 600 m). --quick: the demo world only, 3 repeats.
std::vector<BenchResult> benchSim(const BenchOptions& options);

}  // namespace fsd::agent
