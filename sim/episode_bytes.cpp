#include "sim/episode_bytes.h"

namespace fsd::sim {

namespace {

void putPose(ByteWriter& out, const FilePose& p) {
  out.put(p.position.x).put(p.position.y).put(p.position.z).put(p.yaw_deg);
}

FilePose getPose(ByteReader& in) {
  FilePose p;
  p.position.x = in.get<double>();
  p.position.y = in.get<double>();
  p.position.z = in.get<double>();
  p.yaw_deg = in.get<double>();
  return p;
}

void putExtras(ByteWriter& out, const Extras& extras) {
  out.put<std::uint64_t>(extras.fields.size());
  for (const auto& [key, value] : extras.fields) out.put(key).put(value);
}

Extras getExtras(ByteReader& in) {
  Extras extras;
  const auto n = in.get<std::uint64_t>();
  for (std::uint64_t i = 0; i < n; ++i) {
    std::string key = in.getString();
    extras.fields.emplace_back(std::move(key), in.getString());
  }
  return extras;
}

}  // namespace

void putEpisode(ByteWriter& out, const Episode& e) {
  out.put(e.episode_id).put(e.world).put(e.world_path).put(e.instruction);
  putPose(out, e.start);
  out.put(e.goal.position.x).put(e.goal.position.y).put(e.goal.position.z).put(e.goal.radius_m);
  out.put(e.split.has_value());
  if (e.split) out.put(*e.split);
  out.put<std::uint64_t>(e.reference_path.size());
  for (const FilePose& p : e.reference_path) putPose(out, p);
  out.put<std::uint64_t>(e.reference_actions.size());
  for (Action a : e.reference_actions) out.put(a);
  out.put<std::uint64_t>(e.landmarks.size());
  for (const std::string& l : e.landmarks) out.put(l);
  out.put<std::uint64_t>(e.clauses.size());
  for (const Clause& c : e.clauses) {
    out.put(c.text).put(c.first).put(c.last);
    putExtras(out, c.extras);
  }
  out.put(e.max_steps);
  putExtras(out, e.extras);
}

Episode getEpisode(ByteReader& in) {
  Episode e;
  e.episode_id = in.getString();
  e.world = in.getString();
  e.world_path = in.getString();
  e.instruction = in.getString();
  e.start = getPose(in);
  e.goal.position.x = in.get<double>();
  e.goal.position.y = in.get<double>();
  e.goal.position.z = in.get<double>();
  e.goal.radius_m = in.get<double>();
  if (in.get<bool>()) e.split = in.getString();
  e.reference_path.resize(in.get<std::uint64_t>());
  for (FilePose& p : e.reference_path) p = getPose(in);
  e.reference_actions.resize(in.get<std::uint64_t>());
  for (Action& a : e.reference_actions) a = in.get<Action>();
  e.landmarks.resize(in.get<std::uint64_t>());
  for (std::string& l : e.landmarks) l = in.getString();
  e.clauses.resize(in.get<std::uint64_t>());
  for (Clause& c : e.clauses) {
    c.text = in.getString();
    c.first = in.get<int>();
    c.last = in.get<int>();
    c.extras = getExtras(in);
  }
  e.max_steps = in.get<int>();
  e.extras = getExtras(in);
  return e;
}

}  // namespace fsd::sim
