#include <cmath>

#include "agent/runtime/scenario.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"

namespace fsd::agent {
namespace {

using json::Json;
using json::ObjectReader;

sim::FilePose readPose(const std::string& label, const Json& v, const std::string& ptr) {
  ObjectReader r(label, v, ptr);
  sim::FilePose p;
  const auto pos = r.numbers("position", 3);
  p.position = {pos[0], pos[1], pos[2]};
  p.yaw_deg = worlds::wrapDeg(r.optionalNumber("yaw_deg").value_or(0.0));
  r.finish();
  return p;
}

// The camera's own validation (worlds::Camera), so that a scenario accepts exactly the cameras
// that can be built. Its message "camera: FIELD: expected WHAT, got ..." is turned into this
// file's "FILE: /camera/FIELD: expected WHAT, got <the value as written>".
void checkCamera(ObjectReader& r, const worlds::CameraConfig& camera) {
  try {
    worlds::Camera check(camera);
  } catch (const Error& e) {
    const std::string message = e.what();
    const std::string prefix = "camera: ";
    const auto field_end = message.find(": expected ", prefix.size());
    const auto what_end = message.rfind(", got ");
    if (message.rfind(prefix, 0) != 0 || field_end == std::string::npos ||
        what_end == std::string::npos || what_end < field_end) {
      r.fail("a camera", message);
    }
    const std::string field = message.substr(prefix.size(), field_end - prefix.size());
    const std::size_t what_begin = field_end + std::string(": expected ").size();
    r.failAt(field, message.substr(what_begin, what_end - what_begin));
  }
}

}  // namespace

Scenario parseScenario(const std::string& text, const std::string& label) {
  const Json doc = json::parse(text, label);
  ObjectReader r(label, doc, "");
  const Json& schema = r.require("schema", std::string("\"") + kScenarioSchema + "\"");
  if (schema != kScenarioSchema) {
    json::failValue(label, "/schema", std::string("\"") + kScenarioSchema + "\"", schema);
  }
  Scenario s;
  if (const Json* w = r.get("world")) {
    if (w->is_string() && !w->get<std::string>().empty()) {
      s.world = w->get<std::string>();
      s.world_path = resolveRelativeTo(label, *s.world);
    } else if (w->is_object()) {
      ObjectReader g(label, *w, "/world");
      worlds::GeneratorConfig gen;
      const auto style = g.optionalWord<worlds::Style>(
          "style", [](const std::string& x) { return worlds::parseStyle(x); },
          worlds::styleWords());
      if (!style) g.failAt("style", "one of " + worlds::styleWords());
      gen.style = *style;
      gen.seed = static_cast<std::uint64_t>(g.integer("seed", 0, (1LL << 53)));
      gen.size_m = g.optionalNumber("size").value_or(600.0);
      if (!(gen.size_m >= 100 && gen.size_m <= 3000)) {
        g.failAt("size", "a size from 100 to 3000 metres");
      }
      g.finish();
      s.generate = gen;
    } else {
      json::failValue(label, "/world", "a world file path or {\"style\", \"seed\"}", *w);
    }
  }
  if (const Json* st = r.get("start")) s.start = readPose(label, *st, "/start");

  if (const Json* sc = r.get("script")) {
    if (!sc->is_array()) json::failValue(label, "/script", "an array of action names", *sc);
    std::vector<sim::Action> actions;
    for (std::size_t i = 0; i < sc->size(); ++i) {
      const Json& a = (*sc)[i];
      const auto action = a.is_string() ? sim::parseAction(a.get<std::string>()) : std::nullopt;
      if (!action) {
        json::failValue(label, json::childPointer("/script", i), "one of " + sim::actionNameList(),
                        a);
      }
      actions.push_back(*action);
    }
    s.script = actions;
  }
  if (const Json* ep = r.get("episode")) {
    ObjectReader e(label, *ep, "/episode");
    EpisodeRef ref;
    ref.file = e.string("file");
    ref.file_path = resolveRelativeTo(label, ref.file);
    ref.index = static_cast<int>(e.optionalInteger("index", 0, 1 << 30).value_or(0));
    e.finish();
    s.episode = ref;
  }
  if (const Json* p = r.get("policy")) {
    if (!p->is_string() || p->get<std::string>().empty()) {
      json::failValue(label, "/policy", "a policy name", *p);
    }
    s.policy = p->get<std::string>();
  }
  if (const auto model = r.optionalString("model")) {
    if (!s.policy) r.failAt("model", "no model without a `policy`");
    s.model = *model;
    s.model_path = resolveRelativeTo(label, *model);
  }
  if (const auto seed = r.optionalInteger("seed", 0, 1LL << 53)) {
    if (!s.policy) r.failAt("seed", "no seed without a `policy`");
    s.seed = static_cast<std::uint64_t>(*seed);
  }
  // What drives the UAV: a script or a policy, either of them with an episode that supplies
  // the start, goal and instruction, or an episode alone (oracle playback).
  if ((s.script && s.policy) || (!s.script && !s.policy && !s.episode)) {
    r.fail("a `script` or a `policy` (with or without an `episode`), or an `episode` alone",
           s.script ? "both `script` and `policy`" : "none of them");
  }
  if (!s.world && !s.generate && !s.episode) {
    r.failAt("world",
             "a world file path or {\"style\", \"seed\"} (only an episode may leave it out)");
  }
  if (!s.start && !s.episode) {
    r.failAt("start", "a start {position, yaw_deg} (only an episode may leave it out)");
  }
  if (const auto instr = r.optionalString("instruction")) {
    s.instruction = sim::requireLength(label, "/instruction", *instr, sim::kMaxInstructionChars);
  }
  if (const Json* g = r.get("goal")) {
    ObjectReader gr(label, *g, "/goal");
    sim::Goal goal;
    const auto pos = gr.numbers("position", 3);
    goal.position = {pos[0], pos[1], pos[2]};
    if (gr.has("radius_m")) goal.radius_m = gr.positive("radius_m");
    gr.finish();
    s.goal = goal;
  }
  if (const auto ms = r.optionalInteger("max_steps", 1, 100000)) {
    s.max_steps = static_cast<int>(*ms);
  }
  if (const Json* c = r.get("camera")) {
    ObjectReader cr(label, *c, "/camera");
    s.camera_given = true;
    s.camera.width =
        static_cast<int>(cr.optionalInteger("width", 8, 4096).value_or(s.camera.width));
    s.camera.height =
        static_cast<int>(cr.optionalInteger("height", 8, 4096).value_or(s.camera.height));
    // Checked after each field, so that the first bad field is the one reported.
    if (cr.has("fov_deg")) {
      s.camera.fov_deg = cr.number("fov_deg");
      checkCamera(cr, s.camera);
    }
    if (cr.has("pitch_deg")) {
      s.camera.pitch_deg = cr.number("pitch_deg");
      checkCamera(cr, s.camera);
    }
    cr.finish();
  }
  if (const Json* d = r.get("dump")) {
    ObjectReader dr(label, *d, "/dump");
    s.dump_given = true;
    auto flag = [&](const char* key, bool& out) {
      if (const Json* v = dr.get(key)) {
        if (!v->is_boolean()) json::failValue(label, dr.pointerOf(key), "true or false", *v);
        out = v->get<bool>();
      }
    };
    flag("frames", s.dump.frames);
    flag("depth", s.dump.depth);
    flag("video", s.dump.video);
    dr.finish();
  }
  s.extras = r.finish();
  return s;
}

Scenario loadScenario(const std::string& path) {
  return parseScenario(readTextFile(path), path);
}

std::string scenarioToJson(const Scenario& s) {
  Json doc;
  doc["schema"] = kScenarioSchema;
  if (s.world) {
    doc["world"] = *s.world;
  } else if (s.generate) {
    doc["world"] = {{"style", worlds::toString(s.generate->style)},
                    {"seed", s.generate->seed},
                    {"size", s.generate->size_m}};
  }
  if (s.start) {
    doc["start"] = {{"position", {s.start->position.x, s.start->position.y, s.start->position.z}},
                    {"yaw_deg", s.start->yaw_deg}};
  }
  if (s.instruction) doc["instruction"] = *s.instruction;
  if (s.goal) {
    doc["goal"] = {{"position", {s.goal->position.x, s.goal->position.y, s.goal->position.z}},
                   {"radius_m", s.goal->radius_m}};
  }
  if (s.script) {
    Json names = Json::array();
    for (sim::Action a : *s.script) names.push_back(sim::toString(a));
    doc["script"] = names;
  }
  if (s.episode) doc["episode"] = {{"file", s.episode->file}, {"index", s.episode->index}};
  if (s.policy) doc["policy"] = *s.policy;
  if (s.model) doc["model"] = *s.model;
  if (s.seed) doc["seed"] = *s.seed;
  if (s.max_steps) doc["max_steps"] = *s.max_steps;
  if (s.camera_given) {
    doc["camera"] = {{"width", s.camera.width},
                     {"height", s.camera.height},
                     {"fov_deg", s.camera.fov_deg},
                     {"pitch_deg", s.camera.pitch_deg}};
  }
  if (s.dump_given) {
    doc["dump"] = {{"frames", s.dump.frames}, {"depth", s.dump.depth}, {"video", s.dump.video}};
  }
  json::putExtras(doc, s.extras);
  return json::dumpReadable(doc);
}

void saveScenario(const Scenario& s, const std::string& path) {
  writeFileAtomic(path, scenarioToJson(s));
}

}  // namespace fsd::agent
