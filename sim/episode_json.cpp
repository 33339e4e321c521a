#include <cmath>

#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "sim/episode.h"

namespace fsd::sim {

using json::Json;
using json::ObjectReader;

namespace {

worlds::Vec3 toVec3(const std::vector<double>& v) {
  return {v[0], v[1], v[2]};
}

FilePose readPose(ObjectReader& parent, const std::string& key) {
  ObjectReader r(parent.source(), parent.require(key, "an object {position, yaw_deg}"),
                 parent.pointerOf(key));
  FilePose p;
  p.position = toVec3(r.numbers("position", 3));
  p.yaw_deg = worlds::wrapDeg(r.number("yaw_deg"));
  r.finish();
  return p;
}

Goal readGoal(ObjectReader& parent) {
  ObjectReader r(parent.source(), parent.require("goal", "an object {position}"),
                 parent.pointerOf("goal"));
  Goal g;
  g.position = toVec3(r.numbers("position", 3));
  if (r.has("radius_m")) g.radius_m = r.positive("radius_m");
  r.finish();
  return g;
}

std::vector<FilePose> readReferencePath(ObjectReader& r) {
  std::vector<FilePose> out;
  const Json* v = r.get("reference_path");
  if (!v) return out;
  const std::string ptr = r.pointerOf("reference_path");
  const std::string expected = "an array of [x, y, z, yaw_deg] poses";
  if (!v->is_array() || v->empty()) json::failValue(r.source(), ptr, expected, *v);
  for (std::size_t i = 0; i < v->size(); ++i) {
    const Json& e = (*v)[i];
    const std::string ep = json::childPointer(ptr, i);
    if (!e.is_array() || e.size() != 4) {
      json::failValue(r.source(), ep, "an array of 4 numbers [x, y, z, yaw_deg]", e);
    }
    double n[4];
    for (std::size_t k = 0; k < 4; ++k) {
      n[k] = json::finiteNumber(r.source(), json::childPointer(ep, k), e[k]);
    }
    out.push_back({{n[0], n[1], n[2]}, worlds::wrapDeg(n[3])});
  }
  return out;
}

std::vector<Action> readReferenceActions(ObjectReader& r) {
  std::vector<Action> out;
  const Json* v = r.get("reference_actions");
  if (!v) return out;
  const std::string ptr = r.pointerOf("reference_actions");
  if (!v->is_array() || v->empty()) {
    json::failValue(r.source(), ptr, "an array of action names ending with \"stop\"", *v);
  }
  for (std::size_t i = 0; i < v->size(); ++i) {
    const Json& e = (*v)[i];
    const auto a = e.is_string() ? parseAction(e.get<std::string>()) : std::nullopt;
    if (!a) {
      json::failValue(r.source(), json::childPointer(ptr, i),
                      "an action name (" + actionNameList() + ")", e);
    }
    out.push_back(*a);
  }
  if (out.back() != Action::Stop) {
    json::failValue(r.source(), json::childPointer(ptr, v->size() - 1),
                    "\"stop\" as the last reference action", v->back());
  }
  return out;
}

std::vector<Clause> readClauses(ObjectReader& r, int action_count) {
  std::vector<Clause> out;
  const Json* v = r.get("clauses");
  if (!v) return out;
  const std::string ptr = r.pointerOf("clauses");
  if (!v->is_array()) json::failValue(r.source(), ptr, "an array of {text, actions}", *v);
  for (std::size_t i = 0; i < v->size(); ++i) {
    ObjectReader c(r.source(), (*v)[i], json::childPointer(ptr, i));
    Clause clause;
    clause.text =
        requireLength(r.source(), c.pointerOf("text"), c.string("text"), kMaxInstructionChars);
    const Json& range = c.require("actions", "an array [first, last]");
    const std::string rp = c.pointerOf("actions");
    const long long max = action_count > 0 ? action_count - 1 : 1000000;
    const std::string expected =
        "[first, last], 0-based indices into reference_actions with first "
        "<= last <= " +
        std::to_string(max);
    if (!range.is_array() || range.size() != 2 || !range[0].is_number_integer() ||
        !range[1].is_number_integer()) {
      json::failValue(r.source(), rp, expected, range);
    }
    const long long first = range[0].get<long long>(), last = range[1].get<long long>();
    if (first < 0 || first > last || last > max) json::failValue(r.source(), rp, expected, range);
    clause.first = static_cast<int>(first);
    clause.last = static_cast<int>(last);
    clause.extras = c.finish();
    out.push_back(std::move(clause));
  }
  return out;
}

Episode readEpisode(const Json& doc, const std::string& source, const std::string& file) {
  ObjectReader r(source, doc, "");
  const Json& schema = r.require("schema", std::string("\"") + kEpisodeSchema + "\"");
  if (schema != kEpisodeSchema) {
    json::failValue(source, "/schema", std::string("\"") + kEpisodeSchema + "\"", schema);
  }
  Episode e;
  e.episode_id = requireLength(source, "/episode_id", r.string("episode_id"), kMaxIdChars);
  e.world = requireLength(source, "/world", r.string("world"), kMaxPathChars);
  e.world_path = resolveRelativeTo(file, e.world);
  e.instruction =
      requireLength(source, "/instruction", r.string("instruction"), kMaxInstructionChars);
  e.start = readPose(r, "start");
  e.goal = readGoal(r);
  e.split = r.optionalString("split");
  if (e.split) requireLength(source, "/split", *e.split, kMaxIdChars);
  e.reference_path = readReferencePath(r);
  e.reference_actions = readReferenceActions(r);
  if (!e.reference_path.empty() && !e.reference_actions.empty()) {
    std::size_t moves = 0;
    for (Action a : e.reference_actions) moves += a != Action::Stop;
    if (e.reference_path.size() != moves + 1) {
      r.fail("a reference_path of " + std::to_string(moves + 1) +
                 " poses (the start, then one per reference action other than stop)",
             std::to_string(e.reference_path.size()) + " poses");
    }
  }
  e.landmarks = r.strings("landmarks");
  for (std::size_t i = 0; i < e.landmarks.size(); ++i) {
    requireLength(source, json::childPointer("/landmarks", i), e.landmarks[i], kMaxIdChars);
  }
  e.clauses = readClauses(r, static_cast<int>(e.reference_actions.size()));
  if (const auto m = r.optionalInteger("max_steps", 1, 1000000)) e.max_steps = static_cast<int>(*m);
  e.extras = r.finish();
  return e;
}

Json vec3(worlds::Vec3 v) {
  return Json::array({v.x, v.y, v.z});
}

}  // namespace

std::string requireLength(const std::string& source, const std::string& pointer,
                          const std::string& text, std::size_t max_chars) {
  // Only the first byte of a UTF-8 sequence starts a character (the parser has checked the text).
  std::size_t chars = 0;
  for (unsigned char c : text) chars += (c & 0xC0) != 0x80;
  if (chars > max_chars) {
    throw Error(source + ": " + pointer + ": expected at most " + std::to_string(max_chars) +
                " characters, got " + std::to_string(chars));
  }
  return text;
}

std::vector<Episode> parseEpisodes(const std::string& text, const std::string& label) {
  std::vector<Episode> out;
  std::size_t begin = 0;
  int line = 0;
  while (begin <= text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    ++line;
    const std::string content = text.substr(begin, end - begin);
    begin = end + 1;
    if (content.find_first_not_of(" \t\r") == std::string::npos) {
      if (end == text.size()) break;
      continue;
    }
    const std::string source = label + ":" + std::to_string(line);
    Json doc;
    try {
      doc = json::parse(content, label);
    } catch (const Error& err) {
      // parse() counts lines within the one line it saw; name the file's line instead.
      std::string msg = err.what();
      const std::string prefix = label + ":1:";
      if (msg.rfind(prefix, 0) == 0) msg = source + ":" + msg.substr(prefix.size());
      throw Error(msg);
    }
    out.push_back(readEpisode(doc, source, label));
  }
  return out;
}

std::vector<Episode> loadEpisodes(const std::string& path) {
  return parseEpisodes(readTextFile(path), path);
}

Episode loadEpisode(const std::string& path, int index) {
  auto all = loadEpisodes(path);
  if (index < 0 || index >= static_cast<int>(all.size())) {
    throw Error(path + ": expected an episode index from 0 to " +
                std::to_string(static_cast<long long>(all.size()) - 1) + ", got " +
                std::to_string(index) + " (the file has " + std::to_string(all.size()) +
                " episodes)");
  }
  return std::move(all[static_cast<std::size_t>(index)]);
}

std::string episodeToJson(const Episode& e) {
  Json j;
  j["schema"] = kEpisodeSchema;
  j["episode_id"] = e.episode_id;
  if (e.split) j["split"] = *e.split;
  j["world"] = e.world;
  j["instruction"] = e.instruction;
  j["start"] = {{"position", vec3(e.start.position)},
                {"yaw_deg", worlds::wrapDeg(e.start.yaw_deg)}};
  j["goal"] = {{"position", vec3(e.goal.position)}, {"radius_m", e.goal.radius_m}};
  if (!e.reference_path.empty()) {
    Json path = Json::array();
    for (const FilePose& p : e.reference_path) {
      path.push_back({p.position.x, p.position.y, p.position.z, worlds::wrapDeg(p.yaw_deg)});
    }
    j["reference_path"] = path;
  }
  if (!e.reference_actions.empty()) {
    Json names = Json::array();
    for (Action a : e.reference_actions) names.push_back(toString(a));
    j["reference_actions"] = names;
  }
  if (!e.landmarks.empty()) j["landmarks"] = e.landmarks;
  if (!e.clauses.empty()) {
    Json clauses = Json::array();
    for (const Clause& c : e.clauses) {
      Json cj = {{"text", c.text}, {"actions", {c.first, c.last}}};
      json::putExtras(cj, c.extras);
      clauses.push_back(cj);
    }
    j["clauses"] = clauses;
  }
  if (e.max_steps != kDefaultMaxSteps) j["max_steps"] = e.max_steps;
  json::putExtras(j, e.extras);
  return j.dump();
}

void saveEpisodes(const std::vector<Episode>& episodes, const std::string& path) {
  std::string text;
  for (const Episode& e : episodes) text += episodeToJson(e) + "\n";
  writeFileAtomic(path, text);
}

}  // namespace fsd::sim
