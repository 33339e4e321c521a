#include "agent/baselines/config.h"

#include "agent/baselines/config_json.h"
#include "agent/slow/config_json.h"
#include "core/config_fields.h"

namespace fsd::agent::baselines {

namespace {

constexpr IntField<Config> kFields[] = {
    {"dim", &Config::dim, 8, 1024},
    {"hidden", &Config::hidden, 8, 1024},
    {"image_size", &Config::image_size, 8, 512},
    {"patch", &Config::patch, 2, 64},
    {"max_text_tokens", &Config::max_text_tokens, 4, 4096},
    {"head_hidden", &Config::head_hidden, 8, 4096},
};

const char* const kKinds = "\"random\", \"reactive\", \"seq2seq\" or \"cma\"";

std::optional<ConfigProblem> findProblem(const Config& c) {
  if (auto p = rangeProblem(c, kFields)) return p;
  return divisorProblem("patch", c.patch, "image_size", c.image_size);
}

}  // namespace

const char* toString(Kind k) {
  switch (k) {
    case Kind::Random: return "random";
    case Kind::Reactive: return "reactive";
    case Kind::Seq2Seq: return "seq2seq";
    case Kind::Cma: return "cma";
  }
  return "?";
}

std::optional<Kind> parseKind(const std::string& s) {
  for (Kind k : {Kind::Random, Kind::Reactive, Kind::Seq2Seq, Kind::Cma})
    if (s == toString(k)) return k;
  return std::nullopt;
}

bool isRecurrent(Kind k) {
  return k == Kind::Seq2Seq || k == Kind::Cma;
}

void checkConfig(const Config& c, const std::string& label) {
  if (const auto p = findProblem(c)) throwConfigProblem(label, *p);
  if (c.kind == Kind::Reactive) slow::checkConfig(c.slow, label + ": /slow");
}

Config readConfigObject(const std::string& label, const json::Json& value,
                        const std::string& pointer) {
  json::ObjectReader r(label, value, pointer);
  const std::string schema = std::string("\"") + kBaselineConfigSchema + "\"";
  if (const json::Json* s = r.get("schema"); s && *s != kBaselineConfigSchema)
    json::failValue(label, r.pointerOf("schema"), schema, *s);
  Config c;
  const json::Json& policy = r.require("policy", kKinds);
  const auto kind = policy.is_string() ? parseKind(policy.get<std::string>()) : std::nullopt;
  if (!kind) json::failValue(label, r.pointerOf("policy"), kKinds, policy);
  c.kind = *kind;
  readIntFields(r, c, kFields);
  if (const auto p = findProblem(c)) {
    failAtProblem(r, *p);
    throwConfigProblem(label + ": " + r.pointer(), *p);
  }
  if (const json::Json* v = r.get("slow"))
    c.slow = slow::readConfig(label, *v, r.pointerOf("slow"));
  c.extras = r.finish();
  return c;
}

Config parseConfig(const std::string& text, const std::string& label) {
  const json::Json doc = json::parse(text, label);
  json::ObjectReader r(label, doc, "");
  const std::string schema = std::string("\"") + kBaselineConfigSchema + "\"";
  const json::Json& s = r.require("schema", schema);
  if (s != kBaselineConfigSchema) json::failValue(label, "/schema", schema, s);
  return readConfigObject(label, doc, "");
}

json::Json configToJson(const Config& c) {
  json::Json doc = json::Json::object();
  doc["schema"] = kBaselineConfigSchema;
  doc["policy"] = toString(c.kind);
  writeIntFields(doc, c, kFields);
  if (c.kind == Kind::Reactive) doc["slow"] = slow::configJson(c.slow);
  json::putExtras(doc, c.extras);
  return doc;
}

std::string configJson(const Config& c) {
  return json::dumpReadable(configToJson(c));
}

}  // namespace fsd::agent::baselines
