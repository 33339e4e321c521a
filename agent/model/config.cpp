#include "agent/fast/config_json.h"
#include "agent/model/config_json.h"
#include "agent/slow/config_json.h"
#include "core/files.h"
#include "core/json_reader.h"

namespace fsd::agent::model {

namespace {
Config readFields(json::ObjectReader& r, const std::string& label) {
  const std::string p = r.pointer();
  Config c;
  if (const json::Json* v = r.get("slow")) c.slow = slow::readConfig(label, *v, p + "/slow");
  if (const json::Json* v = r.get("fast")) c.fast = fast::readConfig(label, *v, p + "/fast");
  c.extras = r.finish();
  return c;
}
}  // namespace

Config parseConfig(const std::string& text, const std::string& label) {
  const json::Json doc = json::parse(text, label);
  json::ObjectReader r(label, doc, "");
  const std::string schema = std::string("\"") + kConfigSchema + "\"";
  const json::Json& s = r.require("schema", schema);
  if (s != kConfigSchema) json::failValue(label, "/schema", schema, s);
  return readFields(r, label);
}

Config readConfigObject(const std::string& label, const json::Json& value,
                        const std::string& pointer) {
  json::ObjectReader r(label, value, pointer);
  if (const json::Json* s = r.get("schema"); s && *s != kConfigSchema)
    json::failValue(label, r.pointerOf("schema"), std::string("\"") + kConfigSchema + "\"", *s);
  return readFields(r, label);
}

Config loadConfig(const std::string& path) {
  return parseConfig(readTextFile(path), path);
}

json::Json configToJson(const Config& c) {
  json::Json doc = json::Json::object();
  doc["schema"] = kConfigSchema;
  doc["slow"] = slow::configJson(c.slow);
  doc["fast"] = fast::configJson(c.fast);
  json::putExtras(doc, c.extras);
  return doc;
}

std::string configJson(const Config& c) {
  return json::dumpReadable(configToJson(c));
}

}  // namespace fsd::agent::model
