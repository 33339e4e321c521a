#include "agent/slow/config.h"

#include "agent/slow/config_json.h"
#include "core/config_fields.h"

namespace fsd::agent::slow {

namespace {

// One table for reading, writing and checking the ranges.
constexpr IntField<Config> kFields[] = {
    {"dim", &Config::dim, 8, 1024},
    {"heads", &Config::heads, 1, 64},
    {"mlp_hidden", &Config::mlp_hidden, 1, 8192},
    {"text_blocks", &Config::text_blocks, 0, 24},
    {"fusion_blocks", &Config::fusion_blocks, 1, 24},
    {"queries", &Config::queries, 1, 64},
    {"image_size", &Config::image_size, 8, 512},
    {"patch", &Config::patch, 2, 64},
    {"max_text_tokens", &Config::max_text_tokens, 4, 4096},
};

}  // namespace

std::optional<ConfigProblem> findProblem(const Config& c) {
  if (auto p = rangeProblem(c, kFields)) return p;
  if (auto p = divisorProblem("heads", c.heads, "dim", c.dim)) return p;
  return divisorProblem("patch", c.patch, "image_size", c.image_size);
}

Config compactConfig() {
  Config s;
  s.dim = 64;
  s.heads = 4;
  s.mlp_hidden = 256;
  s.text_blocks = 1;
  s.fusion_blocks = 1;
  s.queries = 8;
  s.image_size = 48;
  s.patch = 16;
  return s;
}

void checkConfig(const Config& c, const std::string& label) {
  if (const auto p = findProblem(c)) throwConfigProblem(label, *p);
}

Config readConfig(const std::string& source, const json::Json& value, const std::string& pointer) {
  json::ObjectReader r(source, value, pointer);
  Config c;
  readIntFields(r, c, kFields);
  if (const auto p = findProblem(c)) {
    failAtProblem(r, *p);
    throwConfigProblem(source + ": " + r.pointer(), *p);
  }
  c.extras = r.finish();
  return c;
}

json::Json configJson(const Config& c) {
  json::Json out = json::Json::object();
  writeIntFields(out, c, kFields);
  json::putExtras(out, c.extras);
  return out;
}

}  // namespace fsd::agent::slow
