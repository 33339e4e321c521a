#include "instructions/detail/manifest.h"

#include "core/files.h"
#include "core/json_reader.h"
#include "instructions/dataset.h"
#include "sim/simulator_json.h"

namespace fsd::instructions::detail {

Manifest readManifest(const std::string& path, bool with_simulator) {
  const json::Json doc = json::parse(readTextFile(path), path);
  json::ObjectReader r(path, doc, "");
  const std::string schema_word = std::string("\"") + kManifestSchema + "\"";
  const json::Json& schema = r.require("schema", schema_word);
  if (schema != kManifestSchema) json::failValue(path, "/schema", schema_word, schema);
  Manifest m;
  const std::string expected = "an object of splits, each {file, episodes}";
  const json::Json& splits = r.require("splits", expected);
  if (!splits.is_object() || splits.empty()) json::failValue(path, "/splits", expected, splits);
  for (const auto& [name, value] : splits.items()) {
    json::ObjectReader s(path, value, json::childPointer("/splits", name));
    ManifestSplit split;
    split.name = name;
    split.file = resolveRelativeTo(path, s.string("file"));
    split.episodes = s.integer("episodes", 0, kMaxDatasetEpisodes);
    split.pointer = s.pointerOf("episodes");
    m.splits.push_back(std::move(split));
  }
  if (with_simulator) {
    m.simulator =
        sim::simulatorConfigFromJson(path, r.require("simulator", "an object"), "/simulator");
  }
  return m;
}

std::string episodeCount(long long n) {
  return std::to_string(n) + (n == 1 ? " episode" : " episodes");
}

const ManifestSplit* findSplit(const Manifest& manifest, const std::string& name) {
  for (const ManifestSplit& s : manifest.splits) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

}  // namespace fsd::instructions::detail
