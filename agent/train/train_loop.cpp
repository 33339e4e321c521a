#include "agent/train/train_loop.h"

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "core/parallel.h"
#include "core/text.h"

namespace fsd::agent::train {

namespace fs = std::filesystem;

namespace {
// ------------------------------------------------------------------------- parameters

std::int64_t totalSize(const nn::ParamList<float>& list) {
  std::int64_t n = 0;
  for (const auto& p : list) n += p.param->size();
  return n;
}

nn::TensorRecord record(const std::string& name, const nn::RMat<float>& m,
                        const std::vector<std::int64_t>& shape) {
  nn::TensorRecord r;
  r.name = name;
  r.dtype = "F32";
  r.shape = shape;
  r.bytes.assign(reinterpret_cast<const char*>(m.data()), sizeof(float) * std::size_t(m.size()));
  return r;
}

void fill(nn::RMat<float>& m, const nn::TensorRecord& r, const std::string& file) {
  if (r.dtype != "F32" || r.bytes.size() != sizeof(float) * std::size_t(m.size()))
    throw Error(file + ": tensor " + r.name + ": expected F32 of " + std::to_string(m.size()) +
                " values");
  std::memcpy(m.data(), r.bytes.data(), r.bytes.size());
}

}  // namespace

void copyValues(const nn::ParamList<float>& from, const nn::ParamList<float>& to) {
  for (std::size_t i = 0; i < from.size(); ++i) to[i].param->value = from[i].param->value;
}

void gradsTo(const nn::ParamList<float>& list, std::vector<float>& out) {
  out.resize(std::size_t(totalSize(list)));
  float* p = out.data();
  for (const auto& n : list) {
    std::memcpy(p, n.param->grad.data(), sizeof(float) * std::size_t(n.param->size()));
    p += n.param->size();
  }
}

void addGrads(const std::vector<float>& g, const nn::ParamList<float>& list) {
  const float* p = g.data();
  for (const auto& n : list) {
    if (!n.param->frozen)
      n.param->grad +=
          Eigen::Map<const nn::RMat<float>>(p, n.param->value.rows(), n.param->value.cols());
    p += n.param->size();
  }
}

// ------------------------------------------------------------------------- the run folder

std::string join(const std::string& dir, const char* name) {
  return (fs::path(dir) / name).string();
}

void checkRunFolder(const std::string& run, const std::string& configText, bool resume) {
  const std::string configFile = join(run, "train_config.json");
  if (!resume) {
    if (fs::exists(run))
      throw Error(run + ": exists; train into a new folder, or pass --resume to continue it");
    return;
  }
  if (!fs::is_regular_file(configFile))
    throw Error(run + ": nothing to resume (no train_config.json)");
  if (readTextFile(configFile) != configText)
    throw Error(configFile + ": differs from this run's config; resume with the same one");
  if (fs::is_regular_file(join(run, "model.safetensors")))
    throw Error(run + ": already finished (model.safetensors exists)");
}

void createRunFolder(const std::string& run, const std::string& configText) {
  fs::create_directories(run);
  writeFileAtomic(join(run, "train_config.json"), configText);
}

void saveCheckpoint(const std::string& path, const Checkpoint& c,
                    const nn::ParamList<float>& params, const nn::AdamW<float>* adam,
                    const std::string& configText) {
  nn::SafetensorsData d;
  d.metadata["fsdvln"] = kCheckpointSchema;
  d.metadata["stage"] = std::to_string(c.stage);
  d.metadata["step"] = std::to_string(c.step);
  d.metadata["adam_steps"] = std::to_string(adam ? adam->steps() : 0);
  d.metadata["normalization"] = fast::normalizationJson(c.normalization);
  d.metadata["train_config"] = configText;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const auto& p = params[i];
    d.tensors.push_back(record("param." + p.name, p.param->value, p.param->shape));
  }
  if (adam) {
    const auto& ap = adam->params();
    for (std::size_t i = 0; i < ap.size(); ++i) {
      d.tensors.push_back(
          record("adam_m." + ap[i].name, adam->firstMoments()[i], ap[i].param->shape));
      d.tensors.push_back(
          record("adam_v." + ap[i].name, adam->secondMoments()[i], ap[i].param->shape));
    }
  }
  nn::writeSafetensors(path, d);
}

int metaInt(const nn::SafetensorsData& d, const std::string& key, const std::string& file) {
  const auto it = d.metadata.find(key);
  if (it == d.metadata.end()) throw Error(file + ": __metadata__/" + key + ": missing");
  try {
    std::size_t used = 0;
    const int v = std::stoi(it->second, &used);
    if (used == it->second.size() && v >= 0) return v;
  } catch (const std::exception&) {
  }
  throw Error(file + ": __metadata__/" + key + ": expected a non-negative integer, got \"" +
              it->second + "\"");
}

// Loads values (and the moments, when `adam` is given) by name; every one must be there.
void loadTensors(const nn::SafetensorsData& d, const std::string& file,
                 const nn::ParamList<float>& params, nn::AdamW<float>* adam) {
  std::map<std::string, const nn::TensorRecord*> byName;
  for (const auto& t : d.tensors) byName[t.name] = &t;
  auto get = [&](const std::string& name) -> const nn::TensorRecord& {
    const auto it = byName.find(name);
    if (it == byName.end()) throw Error(file + ": tensor " + name + ": missing");
    return *it->second;
  };
  for (const auto& p : params) fill(p.param->value, get("param." + p.name), file);
  if (adam) {
    const auto& ap = adam->params();
    for (std::size_t i = 0; i < ap.size(); ++i) {
      fill(adam->firstMoments()[i], get("adam_m." + ap[i].name), file);
      fill(adam->secondMoments()[i], get("adam_v." + ap[i].name), file);
    }
    adam->setSteps(metaInt(d, "adam_steps", file));
  }
}

LossLog::LossLog(const std::string& path, bool resume, int stage, int step) : path_(path) {
  std::string kept = "stage,step,loss,lr,grad_norm,samples_per_s\n";
  if (resume && fs::exists(path)) {
    std::istringstream in(readTextFile(path));
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      int s = 0, k = 0;
      if (std::sscanf(line.c_str(), "%d,%d", &s, &k) != 2) break;
      if (s > stage || (s == stage && k > step)) break;
      kept += line + "\n";
    }
  }
  writeFileAtomic(path, kept);
  out_.open(path, std::ios::app);
  if (!out_) throw Error(path + ": cannot open for appending");
}

void LossLog::row(int stage, int step, double loss, double lr, double gnorm, double rate) {
  out_ << stage << ',' << step << ',' << fixed(loss, 6) << ',' << fixed(lr, 8) << ','
       << fixed(gnorm, 6) << ',' << fixed(rate, 1) << '\n';
  out_.flush();
}

// Runs fn(group, worker) for every group on the pool (core/parallel.h); `worker` names the
// replica a group's passes run on, and the results go by group, so the thread count and the
// order the groups are handed out change nothing.
void forGroups(int groups, int threads, const std::function<void(int, int)>& fn) {
  ParallelOptions po;
  po.threads = threads;
  parallelEpisodes(groups, po, [&](int w, long long g) { fn(int(g), w); });
}

}  // namespace fsd::agent::train
