// The renderer's mesh, without GL: triangle budget, culling chunks, windows as attributes.
#include <catch2/catch.hpp>

#include "render/scene_mesh.h"
#include "support/support.h"
#include "worlds/world_json.h"

using namespace fsd;

TEST_CASE("every shipped world fits the renderer's triangle budget", "[render]") {
  for (const char* name : {"demo", "downtown", "industrial", "park", "village", "harbor"}) {
    const worlds::World world = worlds::loadWorld(test::exampleWorld(name));
    const render::SceneMesh mesh = render::buildSceneMesh(world);
    INFO(name << ": " << world.buildings.size() << " buildings, " << mesh.triangleCount()
              << " triangles");
    CHECK(mesh.triangleCount() > world.buildings.size() * 5);
    // DESIGN.md: a 300-building city in at most ~20k triangles.
    CHECK(mesh.triangleCount() <= 20000);
  }
}

TEST_CASE("a box gives walls, a roof and no bottom, windows ride on its wall vertices",
          "[render]") {
  const worlds::World world = worlds::parseWorld(R"({"schema": "fsdvln.world/1", "buildings": [
      {"id": "a", "shape": "box", "center": [0, 0], "size": [14, 7], "height": 21,
       "color": "red", "windows": "louvered"}]})",
                                                 "t.json");
  const render::SceneMesh mesh = render::buildSceneMesh(world);
  REQUIRE(mesh.building_chunks.size() == 1);
  const render::MeshChunk& c = mesh.building_chunks[0];
  CHECK(c.facade_count == 4 * 2 * 3);          // four walls of two triangles
  CHECK(c.index_count - c.facade_count == 6);  // the roof; the bottom rests on the ground
  CHECK(mesh.ground.index_count == 6);
  CHECK(mesh.streets.index_count == 0);
  // The 14 m wall holds 4 whole columns, the 21 m height 6 whole storeys.
  float max_u = 0, max_v = 0;
  for (std::uint32_t i = c.first_index; i < c.first_index + c.facade_count; ++i) {
    const render::SceneVertex& v = mesh.vertices[mesh.indices[i]];
    CHECK(v.surface == static_cast<std::uint8_t>(render::Surface::Louvered));
    max_u = std::max(max_u, v.cell[0]);
    max_v = std::max(max_v, v.cell[1]);
  }
  CHECK(max_u == Approx(4));
  CHECK(max_v == Approx(6));
  CHECK(c.bounds.max.z == Approx(21));
}

TEST_CASE("streets become quads on the ground", "[render]") {
  const worlds::World world = worlds::parseWorld(R"({"schema": "fsdvln.world/1",
      "streets": [{"from": [-50, 0], "to": [50, 0], "width": 10},
                  {"from": [0, -50], "to": [0, 50], "width": 12}],
      "buildings": []})",
                                                 "t.json");
  const render::SceneMesh mesh = render::buildSceneMesh(world);
  CHECK(mesh.streets.index_count == 12);
  CHECK(mesh.streets.bounds.min.y == Approx(-50));
  CHECK(mesh.streets.bounds.max.x == Approx(50));
  CHECK(mesh.building_chunks.empty());
}
