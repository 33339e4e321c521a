#include "sim/occupancy.h"

#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "sim/detail/occupancy_impl.h"

namespace fsd::sim {

using worlds::Primitive;

OccupancyMap::OccupancyMap(const std::vector<Primitive>& primitives, Config config,
                           const worlds::World* world)
    : config_(config) {
  checkOccupancy(primitives, config_, world);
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

namespace {
// OctoMap's file header, from the library itself (it is a protected member).
struct BinaryHeader : octomap::AbstractOccupancyOcTree {
  static const std::string& text() { return binaryFileHeader; }
};
}  // namespace

// What writeBinaryConst writes, byte for byte, but without the " done." that Debian's build of
// the library prints on stderr after it: the header lines, then the nodes through the template
// code compiled here, where OctoMap's debug output is off (sim/detail/occupancy_impl.h).
void OccupancyMap::writeBinary(const std::string& path) const {
  const octomap::OcTree& tree = impl_->tree;
  std::ostringstream out;
  out << BinaryHeader::text()
      << "\n# (feel free to add / change comments, but leave the first line as it is!)\n#\n";
  out << "id " << tree.getTreeType() << std::endl;
  out << "size " << tree.size() << std::endl;
  out << "res " << tree.getResolution() << std::endl;
  out << "data" << std::endl;
  tree.writeBinaryData(out);
  if (!out.good()) throw Error(path + ": could not encode the octree");
  writeFileAtomic(path, out.str());
}

}  // namespace fsd::sim
