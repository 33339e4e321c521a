// The GL-free half of the scene renderer: a world's worlds/ primitives, ground and streets turned
// into one indexed triangle mesh, grouped into spatial chunks that the renderer culls against the
// view frustum. Window patterns are not geometry: each facade vertex carries its window-cell
// coordinates and style, and the fragment shader draws the windows (render/scene_shaders.cpp).
#pragma once

#include <cstdint>
#include <vector>

#include "worlds/geometry.h"
#include "worlds/world.h"

namespace fsd::render {

// What the fragment shader paints on a surface (the vertex's colour alpha).
enum class Surface : std::uint8_t {
  Plain = 0,  // roofs, caps, trunks, crowns: the vertex colour, lit
  Grid = 1,   // the window styles of worlds::Windows, on building facades only
  Louvered = 2,
  Fan = 3,
  Ribbon = 4,
  Glass = 5,
  Ground = 6,
  Street = 7,
};

Surface facadeSurface(worlds::Windows windows);

struct SceneVertex {
  float position[3];
  float normal[3];
  // Facades: window cells, (column, storey); each facade holds a whole number of cells so that
  // no window is cut at an edge. Elsewhere: metres in the surface, for the shader's variation.
  float cell[2];
  std::uint8_t color[3];
  std::uint8_t surface;  // a Surface
};
static_assert(sizeof(SceneVertex) == 36, "the GL vertex layout assumes 36 bytes");

// A contiguous run of indices with the bounds of what it draws: first the triangles with
// windows (drawn by the facade program), then the plain ones.
struct MeshChunk {
  std::uint32_t first_index = 0;
  std::uint32_t facade_count = 0;  // indices of window-bearing triangles, at the start
  std::uint32_t index_count = 0;   // all indices, facade ones included
  worlds::Aabb bounds;
};

struct SceneMesh {
  std::vector<SceneVertex> vertices;
  std::vector<std::uint32_t> indices;
  std::vector<MeshChunk> building_chunks;  // buildings, grouped by grid cell
  MeshChunk streets;                       // drawn with a depth offset above the ground
  MeshChunk ground;                        // the bounds' rectangle at z = 0
  std::size_t triangleCount() const { return indices.size() / 3; }
};

struct MeshConfig {
  int round_segments = 12;  // around cylinders, round frusta and spheres
  int sphere_bands = 4;     // latitude bands per hemisphere (domes)
  int crown_segments = 8;   // tree crowns and trunks are many and small: coarser
  int crown_bands = 3;
  double column_m = 3.5;  // target window column width; rounded to whole cells per facade
  double storey_m = 3.5;  // target storey height
  int chunk_grid = 8;     // the buildings are grouped into chunk_grid x chunk_grid cells
};

// The mesh of a world: every building's primitives (worlds::decompose), the streets and the
// ground. Bottom faces resting on the ground are left out (never seen).
SceneMesh buildSceneMesh(const worlds::World& world, const MeshConfig& config = {});

}  // namespace fsd::render
