#include "render/scene_mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fsd::render {

using worlds::Aabb;
using worlds::Primitive;
using worlds::PrimitiveKind;
using worlds::PrimitiveRole;
using worlds::Vec3;

Surface facadeSurface(worlds::Windows windows) {
  switch (windows) {
    case worlds::Windows::Grid: return Surface::Grid;
    case worlds::Windows::Louvered: return Surface::Louvered;
    case worlds::Windows::Fan: return Surface::Fan;
    case worlds::Windows::Ribbon: return Surface::Ribbon;
    case worlds::Windows::Glass: return Surface::Glass;
    case worlds::Windows::None: break;
  }
  return Surface::Plain;
}

namespace {

// Anything this close to the ground rests on it: its bottom face is never seen.
constexpr double kOnGround = 0.05;

struct Rgb3 {
  std::uint8_t r, g, b;
};

Rgb3 scaled(worlds::Rgb c, double s) {
  auto f = [s](std::uint8_t v) {
    return static_cast<std::uint8_t>(std::clamp(std::lround(v * s), 0L, 255L));
  };
  return {f(c.r), f(c.g), f(c.b)};
}

class MeshWriter {
 public:
  MeshWriter(SceneMesh& mesh, const MeshConfig& config) : mesh_(mesh), config_(config) {}

  // Colour and surface of what is emitted next.
  void paint(Rgb3 color, Surface surface) {
    color_ = color;
    surface_ = surface;
  }

  std::uint32_t vertex(Vec3 p, Vec3 n, double cu, double cv) {
    SceneVertex v;
    v.position[0] = static_cast<float>(p.x);
    v.position[1] = static_cast<float>(p.y);
    v.position[2] = static_cast<float>(p.z);
    v.normal[0] = static_cast<float>(n.x);
    v.normal[1] = static_cast<float>(n.y);
    v.normal[2] = static_cast<float>(n.z);
    v.cell[0] = static_cast<float>(cu);
    v.cell[1] = static_cast<float>(cv);
    v.color[0] = color_.r;
    v.color[1] = color_.g;
    v.color[2] = color_.b;
    v.surface = static_cast<std::uint8_t>(surface_);
    mesh_.vertices.push_back(v);
    return static_cast<std::uint32_t>(mesh_.vertices.size() - 1);
  }

  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    const bool facade = surface_ >= Surface::Grid && surface_ <= Surface::Glass;
    (facade ? facade_ : plain_).insert((facade ? facade_ : plain_).end(), {a, b, c});
  }

  // Closes a chunk: its window-bearing triangles first, then the plain ones.
  void finishChunk(MeshChunk& chunk) {
    chunk.first_index = static_cast<std::uint32_t>(mesh_.indices.size());
    chunk.facade_count = static_cast<std::uint32_t>(facade_.size());
    chunk.index_count = static_cast<std::uint32_t>(facade_.size() + plain_.size());
    mesh_.indices.insert(mesh_.indices.end(), facade_.begin(), facade_.end());
    mesh_.indices.insert(mesh_.indices.end(), plain_.begin(), plain_.end());
    facade_.clear();
    plain_.clear();
  }
  void quad(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    triangle(a, b, c);
    triangle(a, c, d);
  }

  // A flat convex polygon, counter-clockwise seen from the side its normal points to.
  void polygon(const std::vector<Vec3>& ring, Vec3 normal) {
    if (ring.size() < 3) return;
    const std::uint32_t first = vertex(ring[0], normal, ring[0].x, ring[0].y);
    std::uint32_t prev = vertex(ring[1], normal, ring[1].x, ring[1].y);
    for (std::size_t i = 2; i < ring.size(); ++i) {
      const std::uint32_t cur = vertex(ring[i], normal, ring[i].x, ring[i].y);
      triangle(first, prev, cur);
      prev = cur;
    }
  }

  // The side walls between a bottom and a top ring of the same size (counter-clockwise from
  // above). Flat faces get one normal each; `smooth` rings (round things) get radial normals.
  // `facade` sides get whole window cells: columns along the bottom edge, storeys up the wall.
  void sides(const std::vector<Vec3>& bottom, const std::vector<Vec3>& top, bool smooth,
             bool facade, Vec3 axis_center) {
    const std::size_t n = bottom.size();
    const double height = top[0].z - bottom[0].z;
    const double storeys = std::max(1.0, std::round(height / config_.storey_m));
    const double to_storey = storeys / height;
    if (smooth) {
      double perimeter = 0;
      for (std::size_t i = 0; i < n; ++i) perimeter += norm(bottom[(i + 1) % n] - bottom[i]);
      const double columns = std::max(1.0, std::round(perimeter / config_.column_m));
      std::uint32_t prev_b = 0, prev_t = 0;
      for (std::size_t i = 0; i <= n; ++i) {
        const Vec3 b = bottom[i % n], t = top[i % n];
        const double u = columns * static_cast<double>(i) / static_cast<double>(n);
        const Vec3 normal = roundNormal(b, t, axis_center);
        const std::uint32_t vb = vertex(b, normal, facade ? u : u * config_.column_m, 0);
        const std::uint32_t vt =
            vertex(t, normal, facade ? u : u * config_.column_m, facade ? storeys : height);
        if (i > 0) quad(prev_b, vb, vt, prev_t);
        prev_b = vb;
        prev_t = vt;
      }
      return;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = (i + 1) % n;
      const Vec3 edge = bottom[j] - bottom[i];
      const double width = norm(edge);
      if (width < 1e-6) continue;
      const Vec3 along = (1.0 / width) * edge;
      const Vec3 rise = 0.5 * (top[i] + top[j]) - 0.5 * (bottom[i] + bottom[j]);
      const Vec3 normal = normalized(cross(edge, rise));
      const double columns = std::max(1.0, std::round(width / config_.column_m));
      const double to_column = facade ? columns / width : 1.0;
      const double to_row = facade ? to_storey : 1.0;
      auto at = [&](Vec3 p) {
        return vertex(p, normal, dot(p - bottom[i], along) * to_column,
                      (p.z - bottom[0].z) * to_row);
      };
      quad(at(bottom[i]), at(bottom[j]), at(top[j]), at(top[i]));
    }
  }

 private:
  static Vec3 roundNormal(Vec3 b, Vec3 t, Vec3 axis_center) {
    Vec3 radial{b.x - axis_center.x, b.y - axis_center.y, 0};
    const double rb = std::hypot(radial.x, radial.y);
    if (rb < 1e-9) radial = {t.x - axis_center.x, t.y - axis_center.y, 0};
    const Vec3 dir = normalized(radial);
    const double rt = std::hypot(t.x - axis_center.x, t.y - axis_center.y);
    const double h = t.z - b.z;
    return normalized(Vec3{dir.x * h, dir.y * h, rb - rt});
  }

  SceneMesh& mesh_;
  const MeshConfig& config_;
  Rgb3 color_{128, 128, 128};
  Surface surface_ = Surface::Plain;
  std::vector<std::uint32_t> facade_, plain_;  // the open chunk's triangles
};

std::vector<Vec3> ringOf(const std::vector<Vec3>& points, std::size_t first, std::size_t count) {
  return {points.begin() + static_cast<std::ptrdiff_t>(first),
          points.begin() + static_cast<std::ptrdiff_t>(first + count)};
}

std::vector<Vec3> reversed(std::vector<Vec3> ring) {
  std::reverse(ring.begin(), ring.end());
  return ring;
}

// A ring with coincident points (a ridge, an apex) has no area to cap.
bool hasArea(const std::vector<Vec3>& ring) {
  double twice = 0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec3 a = ring[i], b = ring[(i + 1) % ring.size()];
    twice += a.x * b.y - a.y * b.x;
  }
  return std::abs(twice) > 1e-6;
}

void emitPrism(MeshWriter& w, const Primitive& p, Rgb3 wall, Rgb3 cap, Surface facade,
               int segments) {
  const std::vector<Vec3> hull = worlds::hullPoints(p, segments);
  const bool round =
      p.kind == PrimitiveKind::Cylinder || (p.kind == PrimitiveKind::Frustum && p.round);
  const bool cone = p.kind == PrimitiveKind::Frustum && p.round && p.top_radius <= 0;
  const std::size_t ring = cone ? hull.size() - 1 : hull.size() / 2;
  std::vector<Vec3> bottom = ringOf(hull, 0, ring);
  std::vector<Vec3> top = cone ? std::vector<Vec3>(ring, hull.back()) : ringOf(hull, ring, ring);
  const Vec3 axis{p.center.x, p.center.y, bottom[0].z};
  w.paint(wall, facade);
  w.sides(bottom, top, round, facade != Surface::Plain, axis);
  w.paint(cap, Surface::Plain);
  if (!cone && hasArea(top)) w.polygon(top, {0, 0, 1});
  if (bottom[0].z > kOnGround && hasArea(bottom)) w.polygon(reversed(bottom), {0, 0, -1});
}

void emitSphere(MeshWriter& w, const Primitive& p, Rgb3 color, bool upper_half_only, int segments,
                int bands_per_half) {
  const int lon = std::max(3, segments);
  const int bands = std::max(1, bands_per_half) * (upper_half_only ? 1 : 2);
  const double lat0 = upper_half_only ? 0.0 : -worlds::kPi / 2;
  w.paint(color, Surface::Plain);
  std::vector<std::uint32_t> prev_row;
  for (int b = 0; b <= bands; ++b) {
    const double lat = lat0 + (worlds::kPi / 2 - lat0) * b / bands;
    std::vector<std::uint32_t> row;
    for (int i = 0; i <= lon; ++i) {
      const double a = 2 * worlds::kPi * i / lon;
      const Vec3 n{std::cos(lat) * std::cos(a), std::cos(lat) * std::sin(a), std::sin(lat)};
      row.push_back(w.vertex(p.center + p.radius * n, n, p.radius * a, p.radius * lat));
    }
    if (b > 0) {
      for (int i = 0; i < lon; ++i) {
        const std::uint32_t a = prev_row[i], bb = prev_row[i + 1], c = row[i + 1], d = row[i];
        if (b == bands) {
          w.triangle(a, bb, d);  // the pole: the top row is one point
        } else if (b == 1 && !upper_half_only) {
          w.triangle(a, c, d);  // the south pole
        } else {
          w.quad(a, bb, c, d);
        }
      }
    }
    prev_row = std::move(row);
  }
}

void emitPrimitive(MeshWriter& w, const Primitive& p, const worlds::Building& b,
                   const MeshConfig& config) {
  const Surface windows = facadeSurface(b.windows);
  switch (p.role) {
    case PrimitiveRole::Body:
      if (p.kind == PrimitiveKind::Sphere) {
        emitSphere(w, p, scaled(b.rgb, 1.0), false, config.round_segments, config.sphere_bands);
      } else {
        emitPrism(w, p, scaled(b.rgb, 1.0), scaled(b.rgb, 0.82), windows, config.round_segments);
      }
      break;
    case PrimitiveRole::Roof:
      if (p.kind == PrimitiveKind::Sphere) {
        emitSphere(w, p, scaled(b.rgb, 0.95), true, config.round_segments, config.sphere_bands);
      } else {
        emitPrism(w, p, scaled(b.rgb, 0.72), scaled(b.rgb, 0.72), Surface::Plain,
                  config.round_segments);
      }
      break;
    case PrimitiveRole::Trunk:
      emitPrism(w, p, Rgb3{105, 76, 50}, Rgb3{105, 76, 50}, Surface::Plain,
                std::max(3, config.crown_segments / 2));
      break;
    case PrimitiveRole::Crown:
      if (p.kind == PrimitiveKind::Sphere) {
        emitSphere(w, p, scaled(b.rgb, 1.0), false, config.crown_segments, config.crown_bands);
      } else {
        emitPrism(w, p, scaled(b.rgb, 1.0), scaled(b.rgb, 1.0), Surface::Plain,
                  config.crown_segments);
      }
      break;
  }
}

Aabb emptyBounds() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {{inf, inf, inf}, {-inf, -inf, -inf}};
}

void grow(Aabb& a, const Aabb& b) {
  a.min = {std::min(a.min.x, b.min.x), std::min(a.min.y, b.min.y), std::min(a.min.z, b.min.z)};
  a.max = {std::max(a.max.x, b.max.x), std::max(a.max.y, b.max.y), std::max(a.max.z, b.max.z)};
}

void emitGroundAndStreets(MeshWriter& w, SceneMesh& mesh, const worlds::World& world) {
  const worlds::Bounds& bd = world.bounds;
  const Vec3 up{0, 0, 1};
  mesh.streets.bounds = emptyBounds();
  w.paint({62, 62, 66}, Surface::Street);
  for (const worlds::Street& s : world.streets) {
    const worlds::Vec2 d = s.to - s.from;
    const double len = norm(d);
    if (len < 1e-6) continue;
    const worlds::Vec2 across = (0.5 * s.width / len) * worlds::Vec2{-d.y, d.x};
    const Vec3 a{s.from.x - across.x, s.from.y - across.y, 0};
    const Vec3 b{s.to.x - across.x, s.to.y - across.y, 0};
    const Vec3 c{s.to.x + across.x, s.to.y + across.y, 0};
    const Vec3 e{s.from.x + across.x, s.from.y + across.y, 0};
    const double half = 0.5 * s.width;
    w.quad(w.vertex(a, up, 0, -half), w.vertex(b, up, len, -half), w.vertex(c, up, len, half),
           w.vertex(e, up, 0, half));
    for (const Vec3& p : {a, b, c, e}) grow(mesh.streets.bounds, {p, p});
  }
  w.finishChunk(mesh.streets);

  w.paint({118, 128, 108}, Surface::Ground);
  const Vec3 g0{bd.min.x, bd.min.y, 0}, g1{bd.max.x, bd.min.y, 0}, g2{bd.max.x, bd.max.y, 0},
      g3{bd.min.x, bd.max.y, 0};
  w.quad(w.vertex(g0, up, g0.x, g0.y), w.vertex(g1, up, g1.x, g1.y), w.vertex(g2, up, g2.x, g2.y),
         w.vertex(g3, up, g3.x, g3.y));
  w.finishChunk(mesh.ground);
  mesh.ground.bounds = {g0, g2};
}

}  // namespace

SceneMesh buildSceneMesh(const worlds::World& world, const MeshConfig& config) {
  SceneMesh mesh;
  MeshWriter w(mesh, config);
  const std::vector<Primitive> primitives = worlds::decompose(world);

  // Group buildings into grid cells so that the renderer can cull whole cells.
  const int grid = std::max(1, config.chunk_grid);
  const worlds::Bounds& bd = world.bounds;
  const double sx = std::max(bd.max.x - bd.min.x, 1e-6), sy = std::max(bd.max.y - bd.min.y, 1e-6);
  std::vector<std::vector<std::size_t>> cells(static_cast<std::size_t>(grid * grid));
  for (std::size_t i = 0; i < primitives.size(); ++i) {
    const worlds::Vec2 c = world.buildings[static_cast<std::size_t>(primitives[i].building)].center;
    const int cx = std::clamp(static_cast<int>((c.x - bd.min.x) / sx * grid), 0, grid - 1);
    const int cy = std::clamp(static_cast<int>((c.y - bd.min.y) / sy * grid), 0, grid - 1);
    cells[static_cast<std::size_t>(cy * grid + cx)].push_back(i);
  }
  for (const auto& cell : cells) {
    if (cell.empty()) continue;
    MeshChunk chunk;
    chunk.bounds = emptyBounds();
    for (std::size_t i : cell) {
      const Primitive& p = primitives[i];
      emitPrimitive(w, p, world.buildings[static_cast<std::size_t>(p.building)], config);
      grow(chunk.bounds, worlds::boundsOf(p));
    }
    w.finishChunk(chunk);
    if (chunk.index_count > 0) mesh.building_chunks.push_back(chunk);
  }
  emitGroundAndStreets(w, mesh, world);
  return mesh;
}

}  // namespace fsd::render
