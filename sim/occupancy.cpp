#include "sim/occupancy.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <thread>

#include "core/error.h"
#include "core/files.h"

namespace fsd::sim {

using worlds::Primitive;
using worlds::Vec3;

namespace {
// Hits this close behind the voxel entry are taken as the voxel's own surface (in voxels).
constexpr double kRefineWindowVoxels = 2.5;
// A cast re-starts this many times past voxels that only graze a primitive (then the voxel
// face is the answer).
constexpr int kMaxRecasts = 16;
// Voxels per coarse cell edge (a power of two keeps the cells aligned with OctoMap's voxels);
// each cell also keeps which of its 8 octants (kCoarse / 2 voxels a side) hold occupied voxels.
constexpr int kCoarse = 4;
constexpr int kHalf = kCoarse / 2;
// OctoMap's key of the voxel [0, res) on each axis.
constexpr int kKeyOffset = 32768;
// The distance field's cap, in coarse cells.
constexpr int kFar = 255;
// Rays leap over the empty box around a cell this far from any occupied one (nearer, a leap
// costs more than the plain cell-by-cell steps it saves).
constexpr int kLeap = 3;

octomap::point3d pt(Vec3 v) { return octomap::point3d(float(v.x), float(v.y), float(v.z)); }

int floorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// Where the ray o + t r enters and leaves the axis-aligned cube of half size h around c
// (entry clamped to t >= 0).
std::pair<double, double> cubeSpan(Vec3 o, Vec3 r, Vec3 c, double h) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  const double oc[3] = {o.x - c.x, o.y - c.y, o.z - c.z}, rd[3] = {r.x, r.y, r.z};
  for (int k = 0; k < 3; ++k) {
    if (rd[k] == 0) continue;
    const double ta = (-h - oc[k]) / rd[k], tb = (h - oc[k]) / rd[k];
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
  }
  return {t0, std::max(t0, t1)};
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

struct OccupancyMap::Impl {
  octomap::OcTree tree;
  double res;
  std::vector<Primitive> primitives;
  // Coarse cells of kCoarse^3 voxels, aligned with the voxels, over the occupied voxels' box:
  // `dist` is the Chebyshev distance (in cells, capped at kFar) to the nearest cell holding an
  // occupied voxel (0 for such a cell), so a ray leaps over empty space a whole empty box at a
  // time; `octants` says which octants of a cell hold occupied voxels, so that OctoMap's
  // castRay walks only those (a voxel-by-voxel walk of 100 m of empty street costs ~10 us).
  double coarse = 0;
  int c0[3] = {0, 0, 0}, n[3] = {0, 0, 0};
  std::vector<std::uint8_t> dist, octants;
  // Per coarse cell, the primitives whose bounds come within a refinement window of it (CSR):
  // the exact surface behind a voxel hit is looked for among these only.
  std::vector<std::uint32_t> first;
  std::vector<std::uint32_t> owners;
  explicit Impl(double r) : tree(r), res(r) {}

  std::size_t index(const int c[3]) const {
    return (static_cast<std::size_t>(c[2]) * n[1] + c[1]) * n[0] + c[0];
  }

  // The keys of the voxels that the primitive's surface passes through, appended as Morton
  // codes. A ray that enters the primitive does so at a surface point, inside a voxel its walk
  // visits: marking every such voxel stops every ray, however it grazes an edge, and a face
  // gets a single layer (a solid fill would cost a voxel per cubic metre for nothing; exact
  // depths come from the refinement). The test is on the voxel centre's signed distance sd,
  // the primitive being convex: a voxel meets the half-space behind a face of unit normal n
  // only if sd < h(n) = res / 2 (|nx| + |ny| + |nz|), its half extent along n; outside, n is
  // the direction to the nearest surface point, and inside every face's n may count, hence
  // the primitive's largest h.
  void surfaceKeys(const Primitive& p, std::vector<std::uint64_t>& out) const {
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
              const double h = gn > 0 ? 0.5 * res * (std::abs(g[0]) + std::abs(g[1]) + std::abs(g[2])) / gn
                                      : hi;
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

  void build(const std::vector<Primitive>& prims) {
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
  void grow(octomap::OcTreeNode* node, const std::uint64_t* b, const std::uint64_t* e, int bit,
            float value) {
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
  void distanceField() {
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

  void ownerLists(const std::vector<Primitive>& prims) {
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

  // One ray being cast: o + t r, t in units of |r|, nothing counted at or past `limit`.
  struct Ray {
    double o[3], r[3], inv[3];
    Vec3 origin, ray;
    double rn, limit;
    bool refine;
    double t_skip = 0;  // past the last voxel that only grazed a primitive
    Ray(Vec3 orig, Vec3 dir, double lim, bool ref)
        : o{orig.x, orig.y, orig.z}, r{dir.x, dir.y, dir.z}, origin(orig), ray(dir),
          rn(norm(dir)), limit(lim), refine(ref) {
      for (int k = 0; k < 3; ++k) {
        inv[k] = r[k] != 0 ? 1 / r[k] : std::numeric_limits<double>::infinity();
      }
    }
  };

  // The first surface in [t_a, t_b] (OctoMap's castRay, refined by the exact primitives near
  // the voxel it stops at), or a negative number when there is none.
  double castSegment(Ray& q, double t_a, double t_b, std::size_t cell) const {
    const octomap::point3d dir = pt(q.ray);
    // castRay stops at voxel centres farther than its range: reach the last voxel of the span.
    const double pad = res;
    double t_from = std::max(t_a, q.t_skip);
    for (int attempt = 0; attempt <= kMaxRecasts; ++attempt) {
      const Vec3 o = q.origin + t_from * q.ray;
      octomap::point3d end;
      const double range = (std::min(t_b, q.limit) - t_from) * q.rn;
      if (range <= 0) return -1;
      if (!tree.castRay(pt(o), dir, end, true, range + pad)) return -1;
      const Vec3 c{end.x(), end.y(), end.z()};
      const auto span = cubeSpan(o, q.ray, c, 0.5 * res);
      const double t_voxel = t_from + span.first;
      if (t_voxel >= q.limit) return -1;
      if (!q.refine || attempt == kMaxRecasts) return t_voxel;
      // The exact surface lies in or just behind this voxel: ask the primitives near it.
      const double cc[3] = {c.x, c.y, c.z};
      int vc[3];
      bool inside = true;
      for (int a = 0; a < 3; ++a) {
        vc[a] = static_cast<int>(std::floor(cc[a] / coarse)) - c0[a];
        inside = inside && vc[a] >= 0 && vc[a] < n[a];
      }
      const std::size_t hit_cell = inside ? index(vc) : cell;
      const double window = t_voxel + kRefineWindowVoxels * res * std::sqrt(3.0) / q.rn;
      const double t_max = std::min(window, q.limit);
      double best = std::numeric_limits<double>::infinity();
      for (std::uint32_t k = first[hit_cell]; k < first[hit_cell + 1]; ++k) {
        const auto t = worlds::intersectRay(primitives[owners[k]], q.origin, q.ray,
                                            std::min(best, t_max));
        if (t && *t < best) best = *t;
      }
      if (best <= window) return std::min(best, q.limit);
      // Only a voxel the surface passes near was crossed, not the surface: go on past it, by
      // more than float rounding of the origin (OctoMap works in floats: a point on a voxel
      // face may land in the voxel just left).
      t_from += span.second + 1e-4 * res / q.rn;
      q.t_skip = t_from;  // the next span may start inside this voxel: not again
      if (t_from >= t_b) return -1;
    }
    return -1;
  }

  // The octants of coarse cell `idx` that the ray crosses in [t_a, t_b], in order; OctoMap is
  // asked only in those holding occupied voxels.
  double castCell(Ray& q, double t_a, double t_b, std::size_t idx, const int cell[3]) const {
    const std::uint8_t mask = octants[idx];
    double cuts[5];
    int nc = 0;
    cuts[nc++] = t_a;
    double mid[3];
    for (int k = 0; k < 3; ++k) {
      mid[k] = (c0[k] + cell[k] + 0.5) * coarse;
      if (q.r[k] == 0) continue;
      const double t = (mid[k] - q.o[k]) * q.inv[k];
      if (t > t_a && t < t_b) cuts[nc++] = t;
    }
    for (int i = 2; i < nc; ++i) {  // at most three cuts
      for (int j = i; j > 1 && cuts[j] < cuts[j - 1]; --j) std::swap(cuts[j], cuts[j - 1]);
    }
    cuts[nc] = t_b;
    for (int s = 0; s < nc; ++s) {
      const double a = cuts[s], b = cuts[s + 1];
      if (b <= q.t_skip) continue;
      const double tm = 0.5 * (a + b);
      int bit = 0;
      for (int k = 0; k < 3; ++k) bit |= (q.o[k] + tm * q.r[k] >= mid[k] ? 1 : 0) << k;
      if (!(mask & (1u << bit))) continue;
      const double hit = castSegment(q, a, b, idx);
      if (hit >= 0) return hit;
    }
    return -1;
  }

  // A 3D-DDA over the coarse cells that leaps across boxes of empty cells.
  double cast(Ray& q) const {
    const double C = coarse;
    double t0 = 0, t1 = q.limit;
    for (int k = 0; k < 3; ++k) {
      const double lo = c0[k] * C, hi = (c0[k] + n[k]) * C;
      if (q.r[k] == 0) {
        if (q.o[k] < lo || q.o[k] >= hi) return q.limit;
        continue;
      }
      const double ta = (lo - q.o[k]) * q.inv[k], tb = (hi - q.o[k]) * q.inv[k];
      t0 = std::max(t0, std::min(ta, tb));
      t1 = std::min(t1, std::max(ta, tb));
    }
    if (t0 >= t1) return q.limit;
    int cell[3], step[3];
    double t_next[3], t_delta[3];
    const std::ptrdiff_t stride[3] = {1, n[0], static_cast<std::ptrdiff_t>(n[0]) * n[1]};
    // Entry cell and the t at which the ray leaves it along each axis.
    auto place = [&] {
      for (int k = 0; k < 3; ++k) {
        if (q.r[k] == 0) continue;
        t_next[k] = ((c0[k] + cell[k] + (step[k] > 0 ? 1 : 0)) * C - q.o[k]) * q.inv[k];
      }
    };
    for (int k = 0; k < 3; ++k) {
      const double p = q.o[k] + t0 * q.r[k];
      cell[k] = std::clamp(static_cast<int>(std::floor(p / C)) - c0[k], 0, n[k] - 1);
      step[k] = q.r[k] > 0 ? 1 : (q.r[k] < 0 ? -1 : 0);
      t_delta[k] = step[k] != 0 ? C * std::abs(q.inv[k]) : std::numeric_limits<double>::infinity();
      t_next[k] = std::numeric_limits<double>::infinity();
    }
    place();
    std::ptrdiff_t idx = cell[0] * stride[0] + cell[1] * stride[1] + cell[2] * stride[2];
    double t_in = t0;
    // Each step leaves a box of cells through one face, so a ray crosses at most the grid's
    // three extents in cells (plus slack for rounding at shared edges).
    const int max_steps = 2 * (n[0] + n[1] + n[2]) + 8;
    for (int steps = 0; steps < max_steps && t_in < t1; ++steps) {
      const int d = dist[static_cast<std::size_t>(idx)];
      if (d >= kLeap) {
        // Every cell within d - 1 of this one is empty: leave that box in one step.
        const int reach = d - 1;
        double t_exit = std::numeric_limits<double>::infinity();
        int axis = 0;
        for (int k = 0; k < 3; ++k) {
          if (step[k] == 0) continue;
          const int face = step[k] > 0 ? cell[k] + reach + 1 : cell[k] - reach;
          const double t = ((c0[k] + face) * C - q.o[k]) * q.inv[k];
          if (t < t_exit) {
            t_exit = t;
            axis = k;
          }
        }
        if (t_exit >= t1) break;
        t_in = t_exit;
        for (int k = 0; k < 3; ++k) {
          if (k == axis) {
            cell[k] += step[k] * (reach + 1);
          } else {
            const int c = static_cast<int>(std::floor((q.o[k] + t_in * q.r[k]) / C)) - c0[k];
            cell[k] = std::clamp(c, cell[k] - reach, cell[k] + reach);
          }
        }
        if (cell[axis] < 0 || cell[axis] >= n[axis]) break;
        for (int k = 0; k < 3; ++k) cell[k] = std::clamp(cell[k], 0, n[k] - 1);
        place();
        idx = cell[0] * stride[0] + cell[1] * stride[1] + cell[2] * stride[2];
        continue;
      }
      const int axis = t_next[0] < t_next[1] ? (t_next[0] < t_next[2] ? 0 : 2)
                                             : (t_next[1] < t_next[2] ? 1 : 2);
      const double t_out = std::min(t_next[axis], t1);
      if (d == 0) {
        const double hit =
            castCell(q, std::max(0.0, t_in - 1e-6), t_out, static_cast<std::size_t>(idx), cell);
        if (hit >= 0) return hit;
      }
      if (t_next[axis] >= t1) break;
      t_in = t_out;
      cell[axis] += step[axis];
      if (cell[axis] < 0 || cell[axis] >= n[axis]) break;
      t_next[axis] += t_delta[axis];
      idx += step[axis] * stride[axis];
    }
    return q.limit;
  }

  std::size_t auxBytes() const {
    return dist.size() + octants.size() + (first.size() + owners.size()) * sizeof(std::uint32_t);
  }
};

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

double OccupancyMap::castRay(Vec3 origin, Vec3 ray, double max_t) const {
  if (!(norm(ray) > 0)) return max_t;
  double limit = max_t;
  if (ray.z < 0) limit = std::min(limit, std::max(0.0, origin.z) / -ray.z);  // the ground
  if (impl_->dist.empty()) return limit;
  Impl::Ray q(origin, ray, limit, config_.refine_hits);
  return impl_->cast(q);
}

DepthImage OccupancyMap::castDepthImage(const worlds::Pose& pose, const worlds::Camera& camera) const {
  DepthImage img;
  img.width = camera.width();
  img.height = camera.height();
  img.depth.resize(static_cast<std::size_t>(img.width) * img.height);
  const double max_range = camera.config().max_range;
  // Camera::pixelRay's own formula with the axes computed once per image.
  const worlds::Camera::Axes axes = camera.axes(pose);
  std::vector<Vec3> across(static_cast<std::size_t>(img.width));
  for (int u = 0; u < img.width; ++u) {
    across[static_cast<std::size_t>(u)] = ((u + 0.5 - camera.cx()) / camera.fx()) * axes.right;
  }
  auto rows = [&](int v0, int v1) {
    for (int v = v0; v < v1; ++v) {
      const Vec3 down = ((v + 0.5 - camera.cy()) / camera.fy()) * axes.up;
      for (int u = 0; u < img.width; ++u) {
        // The ray's component along the axis is 1, so t is the depth and max_range holds
        // along the axis whatever the pixel.
        const Vec3 ray = axes.forward + across[static_cast<std::size_t>(u)] - down;
        img.depth[static_cast<std::size_t>(v) * img.width + u] =
            static_cast<float>(castRay(pose.position, ray, max_range));
      }
    }
  };
  // Every pixel is cast on its own, so splitting the rows among threads gives the same image.
  const int threads = std::clamp(config_.threads, 1, std::max(1, img.height));
  if (threads == 1) {
    rows(0, img.height);
  } else {
    std::vector<std::thread> pool;
    for (int i = 1; i < threads; ++i) {
      pool.emplace_back(rows, img.height * i / threads, img.height * (i + 1) / threads);
    }
    rows(0, img.height / threads);
    for (auto& t : pool) t.join();
  }
  return img;
}

DepthImage OccupancyMap::castDepthImage(const worlds::Pose& pose,
                                        const worlds::CameraConfig& camera) const {
  return castDepthImage(pose, worlds::Camera(camera));
}

void OccupancyMap::writeBinary(const std::string& path) const {
  std::ostringstream out;
  if (!impl_->tree.writeBinaryConst(out)) throw Error(path + ": could not encode the octree");
  writeFileAtomic(path, out.str());
}

}  // namespace fsd::sim
