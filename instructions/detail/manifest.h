// The parts of a data set's manifest.json that verify and stats read back: the splits it names
// (each a file and a count) and the simulator the references were replayed with. Included only by
// the module's own files and its tests.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sim/simulator.h"

namespace fsd::instructions::detail {

struct ManifestSplit {
  std::string name;
  std::string file;  // resolved against the manifest
  long long episodes = 0;
  std::string pointer;  // of the count, for messages: "/splits/train/episodes"
};

struct Manifest {
  std::vector<ManifestSplit> splits;  // in the manifest's order; never empty
  std::optional<sim::Simulator::Config> simulator;
};

// Throws fsd::Error naming the manifest and the pointer: not fsdvln.manifest/1, no splits, a
// split without a file or count. The simulator is read only when asked for.
Manifest readManifest(const std::string& path, bool with_simulator);

// "1 episode", "4 episodes".
std::string episodeCount(long long n);

// The split of that name, or nullptr.
const ManifestSplit* findSplit(const Manifest& manifest, const std::string& name);

}  // namespace fsd::instructions::detail
