// The occupancy map's build: the voxels of every primitive's surface, the tree grown top down
// over their sorted keys, the coarse cells' octant masks and distance field, and the per-cell
// primitive lists the ray walk refines its hits with.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "sim/detail/occupancy_impl.h"

namespace fsd::sim {

using detail::kCoarse;
using detail::kRefineWindowVoxels;
using detail::pt;
using worlds::Primitive;
using worlds::Vec3;

namespace {
// Each coarse cell also keeps which of its 8 octants (kCoarse / 2 voxels a side) hold occupied
// voxels.
constexpr int kHalf = kCoarse / 2;
// OctoMap's key of the voxel [0, res) on each axis.
constexpr int kKeyOffset = 32768;
// The distance field's cap, in coarse cells.
constexpr int kFar = 255;

int floorDiv(int a, int b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

// LSD radix sort of 48-bit codes, 16 bits a pass (a comparison sort of the few million keys
// of a city costs several times more).
void radixSort(std::vector<std::uint64_t>& v) {
  std::vector<std::uint64_t> tmp(v.size());
  std::vector<std::uint32_t> count(1 << 16);
  for (int shift = 0; shift < 48; shift += 16) {
    std::fill(count.begin(), count.end(), 0);
    for (std::uint64_t x : v) ++count[(x >> shift) & 0xffff];
    std::uint32_t sum = 0;
    for (auto& c : count) {
      const std::uint32_t k = c;
      c = sum;
      sum += k;
    }
    for (std::uint64_t x : v) tmp[count[(x >> shift) & 0xffff]++] = x;
    v.swap(tmp);
  }
}

// Bits of a 16-bit key spread three apart: sorting by the interleaved code inserts the voxels
// in the tree's own depth-first order, so each insertion walks nodes the previous one touched.
std::uint64_t spread3(std::uint64_t v) {
  v &= 0xffff;
  v = (v | (v << 16)) & 0x0000ff0000ffULL;
  v = (v | (v << 8)) & 0x00f00f00f00fULL;
  v = (v | (v << 4)) & 0x0c30c30c30c3ULL;
  v = (v | (v << 2)) & 0x249249249249ULL;
  return v;
}
std::uint64_t morton(unsigned x, unsigned y, unsigned z) {
  return (spread3(x) << 2) | (spread3(y) << 1) | spread3(z);
}
unsigned unspread3(std::uint64_t v) {
  v &= 0x249249249249ULL;
  v = (v | (v >> 2)) & 0x0c30c30c30c3ULL;
  v = (v | (v >> 4)) & 0x00f00f00f00fULL;
  v = (v | (v >> 8)) & 0x0000ff0000ffULL;
  v = (v | (v >> 16)) & 0xffffULL;
  return static_cast<unsigned>(v);
}
}  // namespace

// The keys of the voxels that the primitive's surface passes through, appended as Morton
// codes. A ray that enters the primitive does so at a surface point, inside a voxel its walk
// visits: marking every such voxel stops every ray, however it grazes an edge, and a face
// gets a single layer (a solid fill would cost a voxel per cubic metre for nothing; exact
// depths come from the refinement). The test is on the voxel centre's signed distance sd,
// the primitive being convex: a voxel meets the half-space behind a face of unit normal n
// only if sd < h(n) = res / 2 (|nx| + |ny| + |nz|), its half extent along n; outside, n is
// the direction to the nearest surface point, and inside every face's n may count, hence
// the primitive's largest h.
void OccupancyMap::Impl::surfaceKeys(const Primitive& p, std::vector<std::uint64_t>& out) const {
  const worlds::Aabb b = worlds::boundsOf(p);
  double inner = 0.5 * std::sqrt(3.0);
  if (p.kind == worlds::PrimitiveKind::Box) {
    inner = 0.5 * (std::abs(std::cos(p.yaw)) + std::abs(std::sin(p.yaw)));
  } else if (p.kind == worlds::PrimitiveKind::Cylinder) {
    inner = 0.5 * std::sqrt(2.0);
  }
  const double lo = -inner * res - 1e-9 * res;
  const double hi = 0.5 * std::sqrt(3.0) * res;
  const double eps = 1e-5 * res;
  const octomap::OcTreeKey k0 = tree.coordToKey(pt(b.min - Vec3{res, res, res}));
  const octomap::OcTreeKey k1 = tree.coordToKey(pt(b.max + Vec3{res, res, res}));
  for (unsigned x = k0[0]; x <= k1[0]; ++x) {
    const double cx = (static_cast<int>(x) - kKeyOffset + 0.5) * res;
    for (unsigned y = k0[1]; y <= k1[1]; ++y) {
      const double cy = (static_cast<int>(y) - kKeyOffset + 0.5) * res;
      for (unsigned z = k0[2]; z <= k1[2];) {
        const double cz = (static_cast<int>(z) - kKeyOffset + 0.5) * res;
        const double sd = worlds::signedDistance(p, {cx, cy, cz});
        if (sd >= lo && sd < hi) {
          // h(n) >= res / 2 whatever n: only a centre farther out needs the direction.
          bool mark = sd < 0.5 * res;
          if (!mark) {
            // Outside, the distance is smooth: its gradient is the unit direction n.
            const double g[3] = {worlds::signedDistance(p, {cx + eps, cy, cz}) - sd,
                                 worlds::signedDistance(p, {cx, cy + eps, cz}) - sd,
                                 worlds::signedDistance(p, {cx, cy, cz + eps}) - sd};
            const double gn = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
            const double h =
                gn > 0 ? 0.5 * res * (std::abs(g[0]) + std::abs(g[1]) + std::abs(g[2])) / gn : hi;
            mark = sd < h;
          }
          if (mark) out.push_back(morton(x, y, z));
          ++z;
        } else {
          // The distance changes by at most a voxel per voxel, so the next `off` voxels up
          // the column are still outside the band.
          const double off = sd >= hi ? sd - hi : lo - sd;
          z += std::max(1u, static_cast<unsigned>(off / res));
        }
      }
    }
  }
}

void OccupancyMap::Impl::build(const std::vector<Primitive>& prims) {
  std::vector<std::uint64_t> keys;
  for (const Primitive& p : prims) surfaceKeys(p, keys);
  radixSort(keys);
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  if (keys.empty()) return;
  // Every leaf at the log-odds one occupied update gives (what updateNode(key, true) would
  // set), and so every inner node too (the maximum of its children). The tree is grown top
  // down over the Morton-sorted keys, each node made once, instead of a root-to-leaf descent
  // per voxel and a second pass for the inner nodes (most of the build time).
  const float occupied = tree.getProbHitLog();
  const std::uint64_t k0 = keys.front();
  tree.setNodeValue(octomap::OcTreeKey(static_cast<octomap::key_type>(unspread3(k0 >> 2)),
                                       static_cast<octomap::key_type>(unspread3(k0 >> 1)),
                                       static_cast<octomap::key_type>(unspread3(k0))),
                    occupied, true);
  grow(tree.getRoot(), keys.data(), keys.data() + keys.size(),
       static_cast<int>(tree.getTreeDepth()) - 1, occupied);
  tree.prune();
  int lo[3] = {std::numeric_limits<int>::max(), std::numeric_limits<int>::max(),
               std::numeric_limits<int>::max()};
  int hi[3] = {std::numeric_limits<int>::min(), std::numeric_limits<int>::min(),
               std::numeric_limits<int>::min()};
  for (std::uint64_t m : keys) {
    const int v[3] = {static_cast<int>(unspread3(m >> 2)), static_cast<int>(unspread3(m >> 1)),
                      static_cast<int>(unspread3(m))};
    for (int a = 0; a < 3; ++a) {
      const int c = floorDiv(v[a] - kKeyOffset, kCoarse);
      lo[a] = std::min(lo[a], c);
      hi[a] = std::max(hi[a], c);
    }
  }

  coarse = kCoarse * res;
  for (int a = 0; a < 3; ++a) {
    c0[a] = lo[a];
    n[a] = hi[a] - lo[a] + 1;
  }
  const std::size_t cells = static_cast<std::size_t>(n[0]) * n[1] * n[2];
  octants.assign(cells, 0);
  for (std::uint64_t m : keys) {
    const int v[3] = {static_cast<int>(unspread3(m >> 2)) - kKeyOffset,
                      static_cast<int>(unspread3(m >> 1)) - kKeyOffset,
                      static_cast<int>(unspread3(m)) - kKeyOffset};
    int c[3], bit = 0;
    for (int a = 0; a < 3; ++a) {
      const int q = floorDiv(v[a], kCoarse);
      c[a] = q - c0[a];
      bit |= ((v[a] - q * kCoarse) / kHalf) << a;
    }
    octants[index(c)] |= static_cast<std::uint8_t>(1u << bit);
  }
  distanceField();
  ownerLists(prims);
}

// The children of `node` holding the sorted codes [b, e), split by key bit `bit`.
void OccupancyMap::Impl::grow(octomap::OcTreeNode* node, const std::uint64_t* b,
                              const std::uint64_t* e, int bit, float value) {
  node->setLogOdds(value);
  const int shift = 3 * bit;
  for (const std::uint64_t* p = b; p < e;) {
    const unsigned t = static_cast<unsigned>(*p >> shift) & 7u;
    const std::uint64_t* q = p + 1;
    while (q < e && (static_cast<unsigned>(*q >> shift) & 7u) == t) ++q;
    // Morton triples are (x, y, z) from the top bit; OctoMap's child index is x + 2y + 4z.
    const unsigned child = ((t >> 2) & 1u) | (((t >> 1) & 1u) << 1) | ((t & 1u) << 2);
    octomap::OcTreeNode* c = tree.nodeChildExists(node, child) ? tree.getNodeChild(node, child)
                                                               : tree.createNodeChild(node, child);
    if (bit == 0) {
      c->setLogOdds(value);
    } else {
      grow(c, p, q, bit - 1, value);
    }
    p = q;
  }
}

// Chebyshev distance transform: two raster passes over the 26-neighbourhood are exact for it.
void OccupancyMap::Impl::distanceField() {
  const std::size_t cells = octants.size();
  dist.assign(cells, static_cast<std::uint8_t>(kFar));
  for (std::size_t i = 0; i < cells; ++i) {
    if (octants[i]) dist[i] = 0;
  }
  const std::ptrdiff_t sx = 1, sy = n[0], sz = static_cast<std::ptrdiff_t>(n[0]) * n[1];
  for (int pass = 0; pass < 2; ++pass) {
    const int dir = pass == 0 ? 1 : -1;
    for (int zi = 0; zi < n[2]; ++zi) {
      const int z = pass == 0 ? zi : n[2] - 1 - zi;
      for (int yi = 0; yi < n[1]; ++yi) {
        const int y = pass == 0 ? yi : n[1] - 1 - yi;
        for (int xi = 0; xi < n[0]; ++xi) {
          const int x = pass == 0 ? xi : n[0] - 1 - xi;
          const std::size_t i = static_cast<std::size_t>(z * sz + y * sy + x * sx);
          int best = dist[i];
          if (best == 0) continue;
          // The 13 neighbours already visited in this pass's order.
          for (int dz = -1; dz <= 0; ++dz) {
            const int zz = z + dir * dz;
            if (zz < 0 || zz >= n[2]) continue;
            for (int dy = -1; dy <= 1; ++dy) {
              if (dz == 0 && dy == 1) break;
              const int yy = y + dir * dy;
              if (yy < 0 || yy >= n[1]) continue;
              for (int dx = -1; dx <= 1; ++dx) {
                if (dz == 0 && dy == 0 && dx == 0) break;
                const int xx = x + dir * dx;
                if (xx < 0 || xx >= n[0]) continue;
                best = std::min(best, dist[static_cast<std::size_t>(zz * sz + yy * sy + xx)] + 1);
              }
            }
          }
          dist[i] = static_cast<std::uint8_t>(best);
        }
      }
    }
  }
}

void OccupancyMap::Impl::ownerLists(const std::vector<Primitive>& prims) {
  // A hit voxel's centre is within half a diagonal of the ray, and the window reaches
  // kRefineWindowVoxels diagonals past the voxel's entry.
  const double grow = (kRefineWindowVoxels + 1) * res * std::sqrt(3.0);
  std::vector<std::array<int, 6>> spans;
  spans.reserve(prims.size());
  for (const Primitive& p : prims) {
    const worlds::Aabb b = worlds::boundsOf(p);
    const double mn[3] = {b.min.x - grow, b.min.y - grow, b.min.z - grow};
    const double mx[3] = {b.max.x + grow, b.max.y + grow, b.max.z + grow};
    std::array<int, 6> s{};
    for (int a = 0; a < 3; ++a) {
      s[a] = std::max(0, static_cast<int>(std::floor(mn[a] / coarse)) - c0[a]);
      s[3 + a] = std::min(n[a] - 1, static_cast<int>(std::floor(mx[a] / coarse)) - c0[a]);
    }
    spans.push_back(s);
  }
  first.assign(octants.size() + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t i = 0; i < prims.size(); ++i) {
      const auto& s = spans[i];
      int c[3];
      for (c[2] = s[2]; c[2] <= s[5]; ++c[2]) {
        for (c[1] = s[1]; c[1] <= s[4]; ++c[1]) {
          for (c[0] = s[0]; c[0] <= s[3]; ++c[0]) {
            const std::size_t cell = index(c);
            if (!octants[cell]) continue;
            if (pass == 0) {
              ++first[cell + 1];
            } else {
              owners[first[cell]++] = static_cast<std::uint32_t>(i);
            }
          }
        }
      }
    }
    if (pass == 0) {
      for (std::size_t k = 1; k < first.size(); ++k) first[k] += first[k - 1];
      owners.resize(first.back());
    }
  }
  // The fill moved each cell's start to its end (the next cell's start): shift back.
  for (std::size_t k = first.size() - 1; k > 0; --k) first[k] = first[k - 1];
  first[0] = 0;
}

}  // namespace fsd::sim
