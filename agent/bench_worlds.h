// `fsdvln bench worlds`: how long the city generator takes per style (worlds.generate_ms) and
// how long validating the default downtown city takes (worlds.validate_ms).
#pragma once

#include <vector>

#include "agent/bench.h"

namespace fsd::agent {

// Default 21 repeats per figure; --quick uses a 300 m city and 3 repeats.
std::vector<BenchResult> benchWorlds(const BenchOptions& options);

}  // namespace fsd::agent
