#include "worlds/world_info.h"

#include <algorithm>
#include <cstdio>
#include <map>

#include "core/json_reader.h"
#include "core/text.h"
#include "worlds/describe.h"

namespace fsd::worlds {
namespace {

std::map<Shape, int> shapeCounts(const World& w) {
  std::map<Shape, int> counts;
  for (Shape s : kAllShapes) counts[s] = 0;
  for (const Building& b : w.buildings) ++counts[b.shape];
  return counts;
}

double tallest(const World& w) {
  double t = 0;
  for (const Building& b : w.buildings) t = std::max(t, b.height);
  return t;
}

}  // namespace

std::string worldInfoText(const World& w, const std::string& file) {
  std::string out;
  out += "world      " + file + (w.name.empty() ? "" : " (" + w.name + ")") + "\n";
  if (w.style || w.seed) {
    out += "style      " + std::string(w.style ? toString(*w.style) : "-") +
           (w.seed ? ", seed " + std::to_string(*w.seed) : "") + "\n";
  }
  const Bounds& b = w.bounds;
  out += "bounds     x [" + fixed(b.min.x) + ", " + fixed(b.max.x) + "]  y [" + fixed(b.min.y) +
         ", " + fixed(b.max.y) + "]  z [" + fixed(b.min.z) + ", " + fixed(b.max.z) + "] m" +
         (w.bounds_given ? "" : " (default)") + "\n";
  out += "buildings  " + std::to_string(w.buildings.size()) + ", tallest " + fixed(tallest(w)) +
         " m\n";
  for (const auto& [shape, n] : shapeCounts(w)) {
    if (n == 0) continue;
    char line[80];
    std::snprintf(line, sizeof line, "  %-10s %d\n", std::string(toString(shape)).c_str(), n);
    out += line;
  }
  out += "streets    " + std::to_string(w.streets.size()) + "\n";
  int landmarks = 0;
  for (const Building& bd : w.buildings) landmarks += bd.isLandmark() ? 1 : 0;
  out += "landmarks  " + std::to_string(landmarks) + "\n";
  for (const Building& bd : w.buildings) {
    if (!bd.isLandmark()) continue;
    out += "  " + bd.id + " at (" + fixed(bd.center.x) + ", " + fixed(bd.center.y) +
           "): " + describe(bd) + "\n";
  }
  return out;
}

std::string worldInfoJson(const World& w, const std::string& file) {
  json::Json o;
  o["schema"] = "fsdvln.world_info/1";
  o["file"] = file;
  o["name"] = w.name;
  o["style"] = w.style ? json::Json(toString(*w.style)) : json::Json(nullptr);
  o["seed"] = w.seed ? json::Json(*w.seed) : json::Json(nullptr);
  o["bounds"] = {{"min", {w.bounds.min.x, w.bounds.min.y, w.bounds.min.z}},
                 {"max", {w.bounds.max.x, w.bounds.max.y, w.bounds.max.z}},
                 {"default", !w.bounds_given}};
  o["buildings"] = w.buildings.size();
  json::Json shapes = json::Json::object();
  for (const auto& [shape, n] : shapeCounts(w)) shapes[std::string(toString(shape))] = n;
  o["shapes"] = shapes;
  o["streets"] = w.streets.size();
  o["tallest_m"] = tallest(w);
  json::Json lm = json::Json::array();
  for (const Building& b : w.buildings) {
    if (!b.isLandmark()) continue;
    lm.push_back({{"id", b.id},
                  {"center", {b.center.x, b.center.y}},
                  {"height", b.height},
                  {"description", describe(b)}});
  }
  o["landmarks"] = lm;
  return o.dump() + "\n";
}

}  // namespace fsd::worlds
