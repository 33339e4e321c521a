#include "sim/occupancy.h"

#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "sim/detail/occupancy_impl.h"

namespace fsd::sim {

using worlds::Primitive;

OccupancyMap::OccupancyMap(const std::vector<Primitive>& primitives, Config config)
    : config_(config) {
  if (!(config_.resolution_m > 0)) {
    throw Error("octree resolution: expected a positive number of metres, got " +
                std::to_string(config_.resolution_m));
  }
  impl_ = std::make_unique<Impl>(config_.resolution_m);
  impl_->primitives = primitives;
  impl_->build(primitives);
}

OccupancyMap::~OccupancyMap() = default;

std::size_t OccupancyMap::occupiedLeaves() const {
  std::size_t n = 0;
  for (auto it = impl_->tree.begin_leafs(); it != impl_->tree.end_leafs(); ++it) {
    if (impl_->tree.isNodeOccupied(*it)) ++n;
  }
  return n;
}

std::size_t OccupancyMap::memoryBytes() const {
  return impl_->tree.memoryUsage() + impl_->auxBytes();
}

void OccupancyMap::writeBinary(const std::string& path) const {
  std::ostringstream out;
  if (!impl_->tree.writeBinaryConst(out)) throw Error(path + ": could not encode the octree");
  writeFileAtomic(path, out.str());
}

}  // namespace fsd::sim
