#include "agent/train/train_loop.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

#include "core/cluster.h"
#include "core/error.h"
#include "core/files.h"
#include "core/parallel.h"
#include "core/sha256.h"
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

// ------------------------------------------------------------------------- across the ranks

GroupRange groupShare(int groups) {
  const int R = cluster::size(), r = cluster::rank();
  return {int((long long)r * groups / R), int((long long)(r + 1) * groups / R)};
}

void checkBatchSplits(int groups, const std::string& pointer) {
  const int R = cluster::size();
  if (R > 1 && groups % R != 0)
    throw cluster::AgreedError("train config: " + pointer + ": expected a multiple of the " +
                               std::to_string(R) + " ranks of mpirun -n " + std::to_string(R) +
                               " (each rank takes an equal share of a batch's episode groups), "
                               "got " +
                               std::to_string(groups));
}

GradientSum::GradientSum(const nn::ParamList<float>& params) : params_(params) {
  std::size_t flat = 0, packed = 0;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const auto n = std::size_t(params[i].param->size());
    if (!params[i].param->frozen) {
      segments_.push_back({i, flat, packed, n});
      packed += n;
    }
    flat += n;
  }
  trainable_ = (long long)packed;
}

void GradientSum::sum(const std::vector<std::vector<float>>& groupGrads, GroupRange range,
                      double* scalars, std::size_t scalarCount,
                      const std::function<void()>& whileReducing) {
  nn::zeroGrad(params_);
  if (!cluster::distributed()) {
    for (int g = range.begin; g < range.end; ++g) addGrads(groupGrads[std::size_t(g)], params_);
    if (whileReducing) whileReducing();
    return;
  }
  // The trainable floats, packed, in chunks: each chunk's local sum (its groups in group order,
  // as one process sums them) is finished before its reduction starts, and the reduction runs
  // while the next chunk is summed.
  constexpr std::size_t kChunk = std::size_t(1) << 16;
  packed_.assign(std::size_t(trainable_), 0.f);
  std::vector<cluster::PendingSum> pending;
  std::size_t first = 0;  // the first segment that reaches into the chunk
  for (std::size_t c0 = 0; c0 < packed_.size(); c0 += kChunk) {
    const std::size_t c1 = std::min(packed_.size(), c0 + kChunk);
    for (int g = range.begin; g < range.end; ++g) {
      const float* grad = groupGrads[std::size_t(g)].data();
      for (std::size_t k = first; k < segments_.size() && segments_[k].packed < c1; ++k) {
        const Segment& s = segments_[k];
        const std::size_t a = std::max(c0, s.packed), b = std::min(c1, s.packed + s.size);
        float* to = packed_.data() + a;
        const float* from = grad + s.flat + (a - s.packed);
        for (std::size_t j = 0; j < b - a; ++j) to[j] += from[j];
      }
    }
    while (first < segments_.size() && segments_[first].packed + segments_[first].size <= c1)
      ++first;
    const auto t0 = Clock::now();
    pending.push_back(cluster::startSum(packed_.data() + c0, c1 - c0));
    reduceSeconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
  }
  auto t0 = Clock::now();
  if (scalarCount > 0) cluster::allReduceSum(scalars, scalarCount);
  reduceSeconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
  if (whileReducing) whileReducing();
  t0 = Clock::now();
  for (cluster::PendingSum& p : pending) p.wait();
  reduceSeconds_ += std::chrono::duration<double>(Clock::now() - t0).count();
  for (const Segment& s : segments_) {
    nn::Parameter<float>& p = *params_[s.param].param;
    p.grad += Eigen::Map<const nn::RMat<float>>(packed_.data() + s.packed, p.value.rows(),
                                                p.value.cols());
  }
}

void shareItems(long long n, const std::function<std::size_t(long long)>& bytes,
                const std::function<char*(long long)>& data) {
  if (!cluster::distributed()) return;
  const int R = cluster::size(), me = cluster::rank();
  constexpr std::size_t kBlock = std::size_t(64) << 20;
  for (long long i = 0; i < n;) {
    // The block [i, j): every rank cuts the same blocks (the sizes are the same everywhere).
    long long j = i;
    std::size_t total = 0;
    while (j < n && (j == i || total + bytes(j) <= kBlock)) total += bytes(j++);
    std::string mine;
    for (long long k = i; k < j; ++k)
      if (k % R == me) mine.append(data(k), bytes(k));
    const std::vector<std::string> all = cluster::gather(mine);
    std::string block;
    if (me == 0) {
      block.reserve(total);
      std::vector<std::size_t> at(std::size_t(R), 0);
      for (long long k = i; k < j; ++k) {
        const auto r = std::size_t(k % R);
        block.append(all[r].data() + at[r], bytes(k));
        at[r] += bytes(k);
      }
    }
    block = cluster::broadcast(block);
    std::size_t at = 0;
    for (long long k = i; k < j; ++k) {
      if (k % R != me) std::memcpy(data(k), block.data() + at, bytes(k));
      at += bytes(k);
    }
    i = j;
  }
}

void checkSameWeights(const nn::ParamList<float>& params, const std::string& where) {
  if (!cluster::distributed()) return;
  std::string values;
  for (const auto& p : params)
    values.append(reinterpret_cast<const char*>(p.param->value.data()),
                  sizeof(float) * std::size_t(p.param->size()));
  const std::vector<std::string> all = cluster::gather(sha256Hex(values));
  std::optional<cluster::Failure> failure;
  for (std::size_t r = 1; r < all.size(); ++r)
    if (all[r] != all[0]) {
      failure = cluster::Failure{0, "internal error: " + where + ": the weights of " +
                                        cluster::rankName(int(r)) + " differ from rank 0's"};
      break;
    }
  cluster::agree(failure);
}

std::optional<nn::SafetensorsData> readCheckpointEverywhere(const std::string& path, bool read) {
  std::string bytes;  // "" for none, else "1" and the file's bytes
  onRoot([&] {
    if (read && fs::is_regular_file(path)) bytes = "1" + readTextFile(path);
  });
  bytes = cluster::broadcast(bytes);
  if (bytes.empty()) return std::nullopt;
  std::optional<nn::SafetensorsData> d;
  onEveryRank([&] { d = nn::decodeSafetensors(bytes.substr(1), path); });
  return d;
}

void onRoot(const std::function<void()>& fn) {
  std::exception_ptr failed;
  if (cluster::isRoot()) {
    try {
      fn();
    } catch (...) {
      failed = std::current_exception();
    }
  }
  cluster::agree(failed);
}

void onEveryRank(const std::function<void()>& fn) {
  std::exception_ptr failed;
  try {
    fn();
  } catch (...) {
    failed = std::current_exception();
  }
  cluster::agree(failed);
}

}  // namespace fsd::agent::train
