#include "agent/fast/config.h"

#include "agent/fast/config_json.h"
#include "core/config_fields.h"

namespace fsd::agent::fast {

namespace {

// One table each for reading, writing and checking the ranges.
constexpr IntField<Config> kFields[] = {
    {"dim", &Config::dim, 8, 1024},
    {"heads", &Config::heads, 1, 64},
    {"mlp_hidden", &Config::mlp_hidden, 1, 8192},
    {"blocks", &Config::blocks, 2, 24},
    {"freq_dim", &Config::freq_dim, 2, 1024},
    {"history", &Config::history, 1, 32},
    {"horizon", &Config::horizon, 1, 4},
};
constexpr IntField<DiffusionConfig> kDiffusionFields[] = {
    {"train_steps", &DiffusionConfig::train_steps, 2, 10000},
    {"sample_steps", &DiffusionConfig::sample_steps, 1, 100},
};
const std::string kDiffusion = "diffusion/";

}  // namespace

std::optional<ConfigProblem> findProblem(const Config& c) {
  if (auto p = rangeProblem(c, kFields)) return p;
  if (auto p = rangeProblem(c.diffusion, kDiffusionFields, kDiffusion)) return p;
  if (auto p = divisorProblem("heads", c.heads, "dim", c.dim)) return p;
  if (c.horizon == 3) return ConfigProblem{"horizon", "1, 2 or 4", c.horizon, "", ""};
  if (c.freq_dim % 2) return ConfigProblem{"freq_dim", "an even integer", c.freq_dim, "", ""};
  const auto& d = c.diffusion;
  if (d.sample_steps > d.train_steps)
    return ConfigProblem{kDiffusion + "sample_steps",
                         "at most train_steps (" + std::to_string(d.train_steps) + ")",
                         d.sample_steps, kDiffusion + "train_steps",
                         "at least sample_steps (" + std::to_string(d.sample_steps) + ")"};
  return std::nullopt;
}

void checkConfig(const Config& c, const std::string& label) {
  if (const auto p = findProblem(c)) throwConfigProblem(label, *p);
}

Config readConfig(const std::string& source, const json::Json& value, const std::string& pointer) {
  json::ObjectReader r(source, value, pointer);
  Config c;
  readIntFields(r, c, kFields);
  if (const json::Json* d = r.get("diffusion")) {
    json::ObjectReader dr(source, *d, r.pointerOf("diffusion"));
    readIntFields(dr, c.diffusion, kDiffusionFields);
    if (const auto p = findProblem(c)) failAtProblem(dr, *p, kDiffusion);
    c.diffusion.extras = dr.finish();
  }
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
  json::Json d = json::Json::object();
  writeIntFields(d, c.diffusion, kDiffusionFields);
  json::putExtras(d, c.diffusion.extras);
  out["diffusion"] = d;
  json::putExtras(out, c.extras);
  return out;
}

}  // namespace fsd::agent::fast
