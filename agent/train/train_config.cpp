#include "agent/train/train_config.h"

#include <cmath>

#include "agent/baselines/config_json.h"
#include "agent/model/config_json.h"
#include "core/config_fields.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"

namespace fsd::agent::train {

const char* toString(Loss l) {
  return l == Loss::TwMse ? "tw_mse" : "mse";
}

std::optional<Loss> parseLoss(const std::string& s) {
  if (s == "tw_mse") return Loss::TwMse;
  if (s == "mse") return Loss::Mse;
  return std::nullopt;
}

double TrainConfig::weightDecay() const {
  return std::pow(10.0, -weight_decay_exp);
}

std::string TrainConfig::policy() const {
  return baseline ? baselines::toString(baseline->kind) : "fsd";
}

namespace {

constexpr int kMaxSteps = 10000000;
constexpr IntField<StageConfig> kStageFields[] = {
    {"steps", &StageConfig::steps, 0, kMaxSteps},
    {"episodes", &StageConfig::episodes, 1, 4096},
    {"samples", &StageConfig::samples, 1, 256},
    {"warmup", &StageConfig::warmup, 0, kMaxSteps},
};
constexpr IntField<TrainConfig> kFields[] = {
    {"episodes", &TrainConfig::episodes, 0, 1000000},
    {"weight_decay_exp", &TrainConfig::weight_decay_exp, 1, 12},
    {"lora_rank", &TrainConfig::lora_rank, 1, 256},
    {"log_every", &TrainConfig::log_every, 1, kMaxSteps},
    {"checkpoint_every", &TrainConfig::checkpoint_every, 1, kMaxSteps},
};

struct RealField {
  const char* name;
  double min, max;
};

double readReal(json::ObjectReader& r, const RealField& f, double current) {
  const auto v = r.optionalNumber(f.name);
  if (!v) return current;
  if (!(*v >= f.min && *v <= f.max))
    r.failAt(f.name,
             "a number from " + json::Json(f.min).dump() + " to " + json::Json(f.max).dump());
  return *v;
}

StageConfig readStage(const std::string& label, const json::Json& v, const std::string& pointer,
                      StageConfig s) {
  json::ObjectReader r(label, v, pointer);
  readIntFields(r, s, kStageFields);
  s.lr = readReal(r, {"lr", 1e-8, 1}, s.lr);
  s.min_lr = readReal(r, {"min_lr", 0, 1}, s.min_lr);
  s.clip = readReal(r, {"clip", 1e-6, 1e6}, s.clip);
  if (s.min_lr > s.lr) r.failAt("min_lr", "at most lr (" + json::Json(s.lr).dump() + ")");
  r.finish();
  return s;
}

json::Json stageJson(const StageConfig& s) {
  json::Json o = json::Json::object();
  writeIntFields(o, s, kStageFields);
  o["lr"] = s.lr;
  o["min_lr"] = s.min_lr;
  o["clip"] = s.clip;
  return o;
}

TrainConfig makeDefault() {
  TrainConfig c;
  c.preset = "default";
  c.episodes = 0;
  // The compact model: in the 60-minute budget the slow system's language pathway is limited
  // by samples seen, and this size sees ~8x more than the agent config's defaults (96 x 96
  // frames, width 128) in the same time; docs/internals/train.md has the measurements.
  c.model.slow = slow::compactConfig();
  auto& f = c.model.fast;
  f.dim = 64;
  f.heads = 4;
  f.mlp_hidden = 128;
  f.blocks = 2;
  f.freq_dim = 64;
  f.history = 4;
  c.stage1 = {40000, 16, 8, 2e-3, 500, 1e-5, 1.0};
  c.stage2 = {10000, 16, 8, 5e-4, 100, 1e-5, 1.0};
  c.log_every = 50;
  c.checkpoint_every = 1000;
  return c;
}

// A baseline's run on the fsd preset `c`: the same data, sampling and weights, one stage with
// the baseline's own schedule (docs/internals/baselines.md has the measurements behind it).
TrainConfig baselinePreset(TrainConfig c, baselines::Kind kind) {
  baselines::Config b;
  b.kind = kind;
  const bool tiny = c.preset == "tiny";
  const int scale = c.preset == "long" ? 5 : 2;  // "long": 2.5x the default's steps
  if (tiny) {
    b.dim = b.hidden = b.head_hidden = 16;
    b.image_size = 32;
  }
  b.slow = c.model.slow;
  c.baseline = b;
  c.stage2.steps = 0;
  switch (kind) {
    case baselines::Kind::Random: c.stage1.steps = 0; break;
    case baselines::Kind::Reactive:
      c.stage1 = {40000 * scale / 2, 16, 8, 2e-3, 500, 1e-5, 1.0};
      break;
    case baselines::Kind::Seq2Seq:
    case baselines::Kind::Cma: c.stage1 = {12000 * scale / 2, 16, 1, 2e-3, 300, 1e-5, 1.0}; break;
  }
  if (tiny && c.stage1.steps > 0) c.stage1 = {60, 4, 6, 3e-3, 5, 1e-5, 1.0};
  return c;
}

}  // namespace

const std::vector<std::string>& presetNames() {
  static const std::vector<std::string> names = {"tiny", "default", "long"};
  return names;
}

std::optional<TrainConfig> preset(const std::string& name, const std::string& policy) {
  if (policy != "fsd") {
    const auto kind = baselines::parseKind(policy);
    if (!kind) return std::nullopt;
    auto c = preset(name);
    if (!c) return std::nullopt;
    return baselinePreset(*c, *kind);
  }
  if (name == "default") return makeDefault();
  if (name == "long") {
    TrainConfig c = makeDefault();
    c.preset = "long";
    c.stage1.steps = c.stage1.steps * 5 / 2;
    c.stage2.steps = c.stage2.steps * 5 / 2;
    return c;
  }
  if (name == "tiny") {
    // A model and run for tests and smoke checks: 32x32 frames, one block of each kind.
    TrainConfig c = makeDefault();
    c.preset = "tiny";
    c.episodes = 48;
    auto& s = c.model.slow;
    s.dim = 32;
    s.heads = 2;
    s.mlp_hidden = 64;
    s.text_blocks = 1;
    s.fusion_blocks = 1;
    s.queries = 4;
    s.image_size = 32;
    s.patch = 16;
    auto& f = c.model.fast;
    f.dim = 32;
    f.heads = 2;
    f.mlp_hidden = 64;
    f.blocks = 2;
    f.freq_dim = 32;
    f.history = 4;
    c.stage1 = {120, 4, 6, 3e-3, 10, 1e-5, 1.0};
    c.stage2 = {40, 4, 6, 1e-3, 5, 1e-5, 1.0};
    c.log_every = 5;
    c.checkpoint_every = 50;
    return c;
  }
  return std::nullopt;
}

TrainConfig parseTrainConfig(const std::string& text, const std::string& label) {
  const json::Json doc = json::parse(text, label);
  json::ObjectReader r(label, doc, "");
  const std::string schema = std::string("\"") + kTrainConfigSchema + "\"";
  const json::Json& s = r.require("schema", schema);
  if (s != kTrainConfigSchema) json::failValue(label, "/schema", schema, s);
  std::string base = "default";
  if (const auto p = r.optionalString("preset")) base = *p;
  // A baseline's config starts from that baseline's preset.
  std::optional<baselines::Config> baseline;
  if (const json::Json* b = r.get("baseline"))
    baseline = baselines::readConfigObject(label, *b, "/baseline");
  auto c0 = preset(base, baseline ? baselines::toString(baseline->kind) : "fsd");
  if (!c0) r.failAt("preset", "one of tiny, default, long");
  TrainConfig c = *c0;
  if (baseline) c.baseline = baseline;
  if (const json::Json* seed = r.get("seed")) {
    if (!seed->is_number_unsigned() || seed->get<std::uint64_t>() > (1ULL << 53))
      json::failValue(label, "/seed", "an integer from 0 to 2^53", *seed);
    c.seed = seed->get<std::uint64_t>();
  }
  if (const json::Json* m = r.get("model")) {
    c.model = model::readConfigObject(label, *m, "/model");
  }
  if (const auto l = r.optionalWord<Loss>("loss", parseLoss, "tw_mse, mse")) c.loss = *l;
  readIntFields(r, c, kFields);
  c.tw_max = readReal(r, {"tw_max", 1, 100}, c.tw_max);
  c.stop_weight = readReal(r, {"stop_weight", 0.01, 1000}, c.stop_weight);
  c.turn_weight = readReal(r, {"turn_weight", 0.01, 1000}, c.turn_weight);
  c.unk_rate = readReal(r, {"unk_rate", 0, 1}, c.unk_rate);
  c.aux_weight = readReal(r, {"aux_weight", 0, 100}, c.aux_weight);
  if (const json::Json* v = r.get("stage1")) c.stage1 = readStage(label, *v, "/stage1", c.stage1);
  if (const json::Json* v = r.get("stage2")) c.stage2 = readStage(label, *v, "/stage2", c.stage2);
  if (const json::Json* v = r.get("stage2_lora")) {
    if (!v->is_boolean()) json::failValue(label, "/stage2_lora", "true or false", *v);
    c.stage2_lora = v->get<bool>();
  }
  c.stage2_stale_rate = readReal(r, {"stage2_stale_rate", 0, 1}, c.stage2_stale_rate);
  if (const auto v = r.optionalNumber("stage2_stale_steps")) {
    if (!(*v >= 1 && *v <= 64 && *v == double(int(*v))))
      r.failAt("stage2_stale_steps", "an integer from 1 to 64");
    c.stage2_stale_steps = int(*v);
  }
  if (const auto init = r.optionalString("init")) c.init = *init;
  const bool fitsOnly = c.baseline && c.baseline->kind == baselines::Kind::Random;
  if (c.stage1.steps == 0 && c.stage2.steps == 0 && !fitsOnly)
    r.failAt("stage1", "a stage with steps > 0 (both stages have 0 steps)");
  c.extras = r.finish();
  return c;
}

TrainConfig loadTrainConfig(const std::string& path) {
  return parseTrainConfig(readTextFile(path), path);
}

std::string trainConfigJson(const TrainConfig& c) {
  json::Json doc = json::Json::object();
  doc["schema"] = kTrainConfigSchema;
  doc["preset"] = c.preset;
  doc["seed"] = c.seed;
  doc["model"] = model::configToJson(c.model);
  doc["loss"] = toString(c.loss);
  doc["tw_max"] = c.tw_max;
  doc["stop_weight"] = c.stop_weight;
  doc["turn_weight"] = c.turn_weight;
  doc["unk_rate"] = c.unk_rate;
  doc["aux_weight"] = c.aux_weight;
  writeIntFields(doc, c, kFields);
  doc["stage1"] = stageJson(c.stage1);
  doc["stage2"] = stageJson(c.stage2);
  doc["stage2_lora"] = c.stage2_lora;
  // Written only when used, so that the config files of earlier runs keep their bytes (and
  // --resume accepts them).
  if (c.stage2_stale_rate > 0) {
    doc["stage2_stale_rate"] = c.stage2_stale_rate;
    doc["stage2_stale_steps"] = c.stage2_stale_steps;
  }
  if (!c.init.empty()) doc["init"] = c.init;
  if (c.baseline) doc["baseline"] = baselines::configToJson(*c.baseline);
  json::putExtras(doc, c.extras);
  return json::dumpReadable(doc);
}

}  // namespace fsd::agent::train
