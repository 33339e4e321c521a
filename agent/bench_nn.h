// `fsdvln bench nn`: the neural core's speed on one core. nn.train_gflops is the training
// throughput of a DiT-shaped stack (forward + backward + AdamW, counting 2 x multiply-adds of
// the matrix products); nn.dit_infer_ms is one fast-system inference call (K denoising passes
// with the context's keys/values computed once).
#pragma once

#include <vector>

#include "agent/bench.h"

namespace fsd::agent {

std::vector<BenchResult> benchNn(const BenchOptions& options);

}  // namespace fsd::agent
