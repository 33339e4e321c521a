#include "worlds/world_json.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <utility>

#include "core/files.h"
#include "core/json_reader.h"
#include "core/text.h"
#include "worlds/detail/footprint_grid.h"
#include "worlds/footprint.h"

namespace fsd::worlds {
namespace {

using json::Json;
using json::ObjectReader;

Rgb readRgb(ObjectReader& r) {
  const Json& v = *r.get("rgb");
  if (!v.is_array() || v.size() != 3) {
    json::failValue(r.source(), r.pointerOf("rgb"), "an array of 3 integers from 0 to 255", v);
  }
  int c[3];
  for (int i = 0; i < 3; ++i) {
    const Json& e = v[i];
    const bool ok = e.is_number() && std::isfinite(e.get<double>()) &&
                    e.get<double>() == std::floor(e.get<double>()) && e.get<double>() >= 0 &&
                    e.get<double>() <= 255;
    if (!ok) {
      json::failValue(r.source(), json::childPointer(r.pointerOf("rgb"), i),
                      "an integer from 0 to 255", e);
    }
    c[i] = static_cast<int>(e.get<double>());
  }
  return {static_cast<std::uint8_t>(c[0]), static_cast<std::uint8_t>(c[1]),
          static_cast<std::uint8_t>(c[2])};
}

std::string fmt(double v) {
  return json::describe(Json(v));
}

// The limits are whole metres: "16000", not "16000.0".
std::string limit(double v) {
  return format("%g", v);
}

std::string lengthRange(const char* what) {
  return std::string(what) + " from 0 to " + limit(kMaxBuildingLength) + " metres (exclusive of 0)";
}

void checkLength(ObjectReader& r, const std::string& key, double v, const char* what) {
  if (!(v > 0) || v > kMaxBuildingLength) r.failAt(key, lengthRange(what));
}

std::string coordinateRange() {
  return "a coordinate from -" + limit(kMaxWorldCoordinate) + " to " + limit(kMaxWorldCoordinate) +
         " metres (the world limit)";
}

// Every coordinate of `key` within the world limit, so that nothing built from the world is
// sized by a typo.
void checkCoordinates(ObjectReader& r, const std::string& key, const std::vector<double>& v) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (std::abs(v[i]) > kMaxWorldCoordinate) {
      json::failValue(r.source(), json::childPointer(r.pointerOf(key), i), coordinateRange(),
                      (*r.get(key))[i]);
    }
  }
}

Building readBuilding(const std::string& source, const Json& v, const std::string& ptr) {
  ObjectReader r(source, v, ptr);
  Building b;
  b.id = r.string("id");
  if (b.id == kGroundId) r.failAt("id", "an id other than \"ground\" (it names the ground)");
  const std::string shapeWord = [&] {
    const Json& s = r.require("shape", "one of " + shapeWords());
    if (!s.is_string()) json::failValue(source, r.pointerOf("shape"), "one of " + shapeWords(), s);
    return s.get<std::string>();
  }();
  const auto shape = parseShape(shapeWord);
  if (!shape) r.failAt("shape", "one of " + shapeWords());
  b.shape = *shape;

  const auto center = r.numbers("center", 2);
  b.center = {center[0], center[1]};
  const auto size = r.numbers("size", 2);
  const std::string sizePtr = r.pointerOf("size");
  for (int i = 0; i < 2; ++i) {
    if (!(size[i] > 0) || size[i] > kMaxBuildingLength) {
      json::failValue(source, json::childPointer(sizePtr, i), lengthRange("a size"),
                      (*r.get("size"))[i]);
    }
  }
  b.size = {size[0], size[1]};
  b.height = r.positive("height");
  checkLength(r, "height", b.height, "a height");
  const bool round = b.shape == Shape::Cylinder || b.shape == Shape::Dome || b.shape == Shape::Tree;
  if (round && b.size.x != b.size.y) {
    r.failAt("size", "equal width and depth for a " + std::string(toString(b.shape)) +
                         " (its diameter twice)");
  }
  b.yaw_deg = r.optionalNumber("yaw_deg").value_or(0.0);

  const bool hasRgb = r.has("rgb");
  const auto colorWord = r.optionalWord<Color>(
      "color", [](const std::string& w) { return parseColor(w); }, colorWords());
  if (hasRgb) b.rgb = readRgb(r);
  if (colorWord) {
    b.color = *colorWord;
    if (!hasRgb) b.rgb = colorRgb(b.color);
  } else {
    b.color = hasRgb ? nearestColor(b.rgb) : Color::Grey;
    if (!hasRgb) b.rgb = colorRgb(Color::Grey);
  }

  b.windows = r.optionalWord<Windows>(
                   "windows", [](const std::string& w) { return parseWindows(w); }, windowWords())
                  .value_or(Windows::None);
  const auto roof = r.optionalWord<Roof>(
      "roof", [](const std::string& w) { return parseRoof(w); }, roofWords());
  if (roof) {
    if (!roofAllowed(b.shape, *roof)) {
      r.failAt("roof", allowedRoofWords(b.shape) + " for a " + std::string(toString(b.shape)));
    }
    b.roof = roof;
  } else {
    b.roof = defaultRoof(b.shape);
  }
  b.tags = r.strings("tags");
  b.name = r.optionalString("name").value_or("");

  // Shape parameters: a parameter on a shape that does not use it is left unconsumed, so that
  // finish() warns about it and keeps it.
  const bool tiered = b.shape == Shape::Tiered || b.shape == Shape::Pagoda;
  if (tiered) {
    b.tiers = static_cast<int>(r.optionalInteger("tiers", 2, 20).value_or(3));
    b.taper = r.optionalNumber("taper").value_or(0.75);
    if (!(b.taper > 0 && b.taper <= 1)) r.failAt("taper", "a number in (0, 1]");
  }
  if (b.shape == Shape::LShape) {
    const auto cut = r.optionalNumbers("cut", 2);
    if (cut) {
      for (int i = 0; i < 2; ++i) {
        if (!((*cut)[i] > 0 && (*cut)[i] < 1)) {
          json::failValue(source, json::childPointer(r.pointerOf("cut"), i), "a fraction in (0, 1)",
                          (*r.get("cut"))[i]);
        }
      }
      b.cut = {(*cut)[0], (*cut)[1]};
    }
  }
  const bool pitchedOrSpire = b.shape == Shape::House || b.roof == Roof::Spire;
  if (pitchedOrSpire) {
    const auto rh = r.optionalNumber("roof_height");
    b.roof_height = rh ? *rh : defaultRoofHeight(b);
    if (!(b.roof_height > 0 && b.roof_height < b.height)) {
      r.failAt("roof_height", "a number between 0 and the height (" +
                                  json::describe(Json(b.height)) + "), exclusive");
    }
  }
  if (b.shape == Shape::Dome && b.height < b.size.x / 2) {
    r.failAt("height",
             "at least the dome's radius (" + json::describe(Json(b.size.x / 2)) + ") for a dome");
  }
  if (b.shape == Shape::Tree && b.height < b.size.x) {
    r.failAt("height",
             "at least the crown's diameter (" + json::describe(Json(b.size.x)) + ") for a tree");
  }
  b.extras = r.finish();
  return b;
}

Street readStreet(const std::string& source, const Json& v, const std::string& ptr) {
  ObjectReader r(source, v, ptr);
  Street s;
  const auto from = r.numbers("from", 2);
  const auto to = r.numbers("to", 2);
  checkCoordinates(r, "from", from);
  checkCoordinates(r, "to", to);
  s.from = {from[0], from[1]};
  s.to = {to[0], to[1]};
  if (s.from.x == s.to.x && s.from.y == s.to.y) r.failAt("to", "a point other than `from`");
  s.width = r.positive("width");
  checkLength(r, "width", s.width, "a width");
  s.extras = r.finish();
  return s;
}

Bounds readBounds(const std::string& source, const Json& v, const std::string& ptr) {
  ObjectReader r(source, v, ptr);
  const auto lo = r.numbers("min", 3);
  const auto hi = r.numbers("max", 3);
  checkCoordinates(r, "min", lo);
  checkCoordinates(r, "max", hi);
  for (int i = 0; i < 3; ++i) {
    if (!(hi[i] > lo[i])) {
      json::failValue(
          source, json::childPointer(r.pointerOf("max"), i),
          "a number above min[" + std::to_string(i) + "] (" + json::describe(Json(lo[i])) + ")",
          (*r.get("max"))[i]);
    }
  }
  if (lo[2] > 0) {
    json::failValue(source, json::childPointer(r.pointerOf("min"), 2),
                    "a number <= 0 (the ground is z = 0)", (*r.get("min"))[2]);
  }
  r.finish();
  return {{lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}};
}

std::string countLimit(std::size_t n) {
  return "at most " + std::to_string(kMaxBuildings) + " buildings (the world limit), got " +
         std::to_string(n);
}

}  // namespace

World parseWorld(const std::string& text, const std::string& label) {
  const Json doc = json::parse(text, label);
  ObjectReader r(label, doc, "");
  const Json& schema = r.require("schema", std::string("\"") + kWorldSchema + "\"");
  if (schema != kWorldSchema) {
    json::failValue(label, "/schema", std::string("\"") + kWorldSchema + "\"", schema);
  }
  World w;
  w.name = r.optionalString("name").value_or("");
  if (const Json* seed = r.get("seed")) {
    if (!seed->is_number_unsigned() &&
        !(seed->is_number_integer() && seed->get<long long>() >= 0)) {
      json::failValue(label, "/seed", "a non-negative integer", *seed);
    }
    w.seed = seed->get<std::uint64_t>();
  }
  w.style = r.optionalWord<Style>(
      "style", [](const std::string& s) { return parseStyle(s); }, styleWords());

  const Json& buildings = r.require("buildings", "an array of buildings");
  if (!buildings.is_array())
    json::failValue(label, "/buildings", "an array of buildings", buildings);
  if (buildings.size() > kMaxBuildings) {
    throw Error(label + ": /buildings: expected " + countLimit(buildings.size()));
  }
  w.buildings.reserve(buildings.size());
  for (std::size_t i = 0; i < buildings.size(); ++i) {
    w.buildings.push_back(readBuilding(label, buildings[i], json::childPointer("/buildings", i)));
  }
  if (const Json* streets = r.get("streets")) {
    if (!streets->is_array()) json::failValue(label, "/streets", "an array of streets", *streets);
    for (std::size_t i = 0; i < streets->size(); ++i) {
      w.streets.push_back(readStreet(label, (*streets)[i], json::childPointer("/streets", i)));
    }
  }
  if (const Json* bounds = r.get("bounds")) {
    w.bounds = readBounds(label, *bounds, "/bounds");
    w.bounds_given = true;
  } else {
    w.bounds = defaultBounds(w.buildings);
  }
  w.extras = r.finish();
  validateWorld(w, label);
  return w;
}

World loadWorld(const std::string& path) {
  return parseWorld(readTextFile(path), path);
}

void validateWorld(const World& w, const std::string& label) {
  if (w.buildings.size() > kMaxBuildings) {
    throw Error(label + ": /buildings: expected " + countLimit(w.buildings.size()));
  }
  std::map<std::string, std::size_t> ids;
  for (std::size_t i = 0; i < w.buildings.size(); ++i) {
    const auto [it, fresh] = ids.emplace(w.buildings[i].id, i);
    if (!fresh) {
      throw Error(label + ": /buildings/" + std::to_string(i) +
                  "/id: expected an id no other building has, got \"" + w.buildings[i].id +
                  "\" (also /buildings/" + std::to_string(it->second) + "/id)");
    }
  }

  const Bounds& bb = w.bounds;
  const double lim = kMaxWorldCoordinate;
  const double inf = std::numeric_limits<double>::infinity();
  Extent2 all{{inf, inf}, {-inf, -inf}};
  std::vector<Footprint> prints;
  std::vector<Extent2> extents;
  prints.reserve(w.buildings.size());
  extents.reserve(w.buildings.size());
  for (std::size_t i = 0; i < w.buildings.size(); ++i) {
    const Building& b = w.buildings[i];
    prints.push_back(footprintOf(b));
    extents.push_back(extentOf(prints.back()));
    const Extent2& e = extents.back();
    auto ptr = [&] { return label + ": /buildings/" + std::to_string(i); };
    if (!(e.min.x >= -lim && e.min.y >= -lim && e.max.x <= lim && e.max.y <= lim)) {
      throw Error(ptr() + ": expected a footprint within " + limit(lim) +
                  " metres of the origin on x and y (the world limit), got x [" + fmt(e.min.x) +
                  ", " + fmt(e.max.x) + "], y [" + fmt(e.min.y) + ", " + fmt(e.max.y) + "]");
    }
    if (e.min.x < bb.min.x || e.min.y < bb.min.y || e.max.x > bb.max.x || e.max.y > bb.max.y) {
      throw Error(ptr() + ": expected a footprint inside the bounds x [" + fmt(bb.min.x) + ", " +
                  fmt(bb.max.x) + "], y [" + fmt(bb.min.y) + ", " + fmt(bb.max.y) + "], got x [" +
                  fmt(e.min.x) + ", " + fmt(e.max.x) + "], y [" + fmt(e.min.y) + ", " +
                  fmt(e.max.y) + "]");
    }
    if (b.height > bb.max.z) {
      throw Error(ptr() + "/height: expected at most the bounds' top (" + fmt(bb.max.z) +
                  "), got " + fmt(b.height));
    }
    all.min = {std::min(all.min.x, e.min.x), std::min(all.min.y, e.min.y)};
    all.max = {std::max(all.max.x, e.max.x), std::max(all.max.y, e.max.y)};
  }
  const double bmin[3] = {bb.min.x, bb.min.y, bb.min.z}, bmax[3] = {bb.max.x, bb.max.y, bb.max.z};
  for (int a = 0; a < 3; ++a) {
    if (!(bmin[a] >= -lim && bmax[a] <= lim)) {
      throw Error(label + ": /bounds: expected bounds within " + limit(lim) +
                  " metres of the origin on every axis (the world limit), got [" + fmt(bmin[a]) +
                  ", " + fmt(bmax[a]) + "] on axis " + std::to_string(a));
    }
  }
  if (w.buildings.empty()) return;

  // About one cell per building over the buildings' extent, however they are spread (a column,
  // a cluster, two far apart), and never cells so thin that a long extent needs more than two
  // per building: the grid stays as small as the world, and each footprint is tested only
  // against its neighbours.
  const double n = static_cast<double>(w.buildings.size());
  const double width = all.max.x - all.min.x, depth = all.max.y - all.min.y;
  const double cell =
      std::max({std::sqrt(width * depth / n), std::max(width, depth) / (2 * n), 1e-3});
  detail::FootprintGrid grid(all, cell);
  grid.reserve(prints.size());
  for (std::size_t i = 0; i < prints.size(); ++i) {
    const long first = grid.firstOverlap(prints[i]);
    if (first >= 0) {
      throw Error(label + ": /buildings/" + std::to_string(i) +
                  ": expected a footprint clear of every other building, got one overlapping "
                  "/buildings/" +
                  std::to_string(first) + " (\"" + w.buildings[first].id + "\")");
    }
    grid.add(std::move(prints[i]));
  }
}

namespace {

Json vec2(Vec2 v) {
  return Json::array({v.x, v.y});
}
Json vec3(Vec3 v) {
  return Json::array({v.x, v.y, v.z});
}

Json buildingJson(const Building& b) {
  Json o;
  o["id"] = b.id;
  o["shape"] = toString(b.shape);
  o["center"] = vec2(b.center);
  o["size"] = vec2(b.size);
  o["height"] = b.height;
  if (b.yaw_deg != 0) o["yaw_deg"] = b.yaw_deg;
  o["color"] = toString(b.color);
  o["rgb"] = Json::array({b.rgb.r, b.rgb.g, b.rgb.b});
  if (b.windows != Windows::None) o["windows"] = toString(b.windows);
  if (b.roof && b.roof != defaultRoof(b.shape)) o["roof"] = toString(*b.roof);
  if (b.shape == Shape::Tiered || b.shape == Shape::Pagoda) {
    o["tiers"] = b.tiers;
    o["taper"] = b.taper;
  }
  if (b.shape == Shape::LShape) o["cut"] = vec2(b.cut);
  if (b.shape == Shape::House || b.roof == Roof::Spire) o["roof_height"] = b.roof_height;
  if (!b.tags.empty()) o["tags"] = b.tags;
  if (!b.name.empty()) o["name"] = b.name;
  json::putExtras(o, b.extras);
  return o;
}

}  // namespace

std::string worldToJson(const World& w) {
  Json doc;
  doc["schema"] = kWorldSchema;
  if (!w.name.empty()) doc["name"] = w.name;
  if (w.seed) doc["seed"] = *w.seed;
  if (w.style) doc["style"] = toString(*w.style);
  if (w.bounds_given) {
    doc["bounds"] = {{"min", vec3(w.bounds.min)}, {"max", vec3(w.bounds.max)}};
  }
  Json streets = Json::array();
  for (const Street& s : w.streets) {
    Json o;
    o["from"] = vec2(s.from);
    o["to"] = vec2(s.to);
    o["width"] = s.width;
    json::putExtras(o, s.extras);
    streets.push_back(o);
  }
  if (!w.streets.empty()) doc["streets"] = streets;
  Json buildings = Json::array();
  for (const Building& b : w.buildings) buildings.push_back(buildingJson(b));
  doc["buildings"] = buildings;
  json::putExtras(doc, w.extras);
  return json::dumpReadable(doc);
}

void saveWorld(const World& w, const std::string& path) {
  writeFileAtomic(path, worldToJson(w));
}

}  // namespace fsd::worlds
