#include "agent/train/trainer.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>

#include "agent/fast/diffusion.h"
#include "agent/model/config_json.h"
#include "agent/nn/lora.h"
#include "agent/nn/loss.h"
#include "agent/nn/optim.h"
#include "agent/nn/safetensors.h"
#include "agent/train/baseline_trainer.h"
#include "agent/train/frames.h"
#include "agent/train/train_loop.h"
#include "core/cluster.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "core/parallel.h"
#include "core/sha256.h"
#include "core/text.h"

namespace fsd::agent::train {

namespace fs = std::filesystem;
using nn::Mat;

namespace {

// ------------------------------------------------------------------------- batches

// One episode group's inputs, targets and weights; the network-independent half of a batch.
struct GroupBatch {
  std::vector<int> tokens;
  Mat<float> states, history, noisy, target, weight;  // weight [1 x H W]: w_t m_{t,h}
  std::vector<float> steps;
  std::vector<SampleRef> refs;
  std::vector<int> context_t;  // the waypoint whose VL_sf each sample sees (stage 2)
};

GroupBatch makeGroup(const TrainData& data, const std::vector<SampleRef>& refs,
                     const TrainConfig& config, const fast::Normalization& norm, std::uint64_t seed,
                     bool dropText) {
  const fast::Config& fc = config.model.fast;
  const int W = int(refs.size()), H = fc.horizon, N = fc.history;
  GroupBatch g;
  g.refs = refs;
  Rng rng(seed);
  const EpisodeSamples& e = data.episodes[std::size_t(refs[0].episode)];
  g.tokens = dropText ? dropWords(e.tokens, config.unk_rate, rng) : e.tokens;
  g.states.resize(fast::kStateDim, W);
  g.history.resize(fast::ActionEncoder<float>::kHistoryInput, N * W);
  g.target.resize(fast::kActionDim, H * W);
  g.weight.resize(1, H * W);
  g.noisy.resize(fast::kActionDim, H * W);
  const fast::ActionVector stop = fast::encodeAction(sim::Action::Stop);
  for (int s = 0; s < W; ++s) {
    const int t = refs[std::size_t(s)].t, L = e.length();
    norm.state.normalize(e.states[std::size_t(t)].data(), g.states.col(s).data());
    const std::vector<sim::Action> previous(e.actions.begin(), e.actions.begin() + t);
    fast::historyInputs<float>(previous, N, norm.action, g.history.middleCols(s * N, N));
    const double w = timeWeight(config, t, L);
    for (int h = 0; h < H; ++h) {
      const bool valid = t + h < L;
      const fast::ActionVector a = valid ? fast::encodeAction(e.actions[std::size_t(t + h)]) : stop;
      norm.action.normalize(a.data(), g.target.col(s * H + h).data());
      g.weight(0, s * H + h) = valid ? float(w) : 0.f;
    }
    const int k = rng.integer(0, fc.diffusion.train_steps - 1);
    g.steps.push_back(float(k));
    Mat<float> eps(fast::kActionDim, H);
    fast::gaussianNoise(rng, eps.data(), int(eps.size()));
    fast::addNoise(g.target.middleCols(s * H, H).data(), eps.data(),
                   fast::alphaBar(k, fc.diffusion.train_steps), int(eps.size()),
                   g.noisy.middleCols(s * H, H).data());
    // Drawn only when asked for, so that a run without staleness keeps its random stream.
    int ct = t;
    if (config.stage2_stale_rate > 0 && t > 0 && rng.chance(config.stage2_stale_rate))
      ct = std::max(0, t - config.stage2_stale_steps);
    g.context_t.push_back(ct);
  }
  return g;
}

// sum w m ||pred - target||^2 over the group; dpred gets its gradient divided by `norm` (the
// batch's mask count, DESIGN.md's TW-MSE denominator).
double groupLoss(const Mat<float>& pred, const GroupBatch& g, double norm, Mat<float>& dpred) {
  const Mat<float> diff = pred - g.target;
  double loss = 0;
  dpred.resize(diff.rows(), diff.cols());
  for (Eigen::Index c = 0; c < diff.cols(); ++c) {
    const double w = g.weight(0, c);
    loss += w * double(diff.col(c).squaredNorm());
    dpred.col(c) = diff.col(c) * float(2 * w / norm);
  }
  return loss;
}

// The batch's mask count (the entries of its target chunks before the stop) from the draw
// alone, so that each rank knows it for groups it does not make: the entries whose weight
// makeGroup sets above 0 (w_t >= 1 there).
double maskCount(const TrainData& data, const std::vector<std::vector<SampleRef>>& refs,
                 int horizon) {
  double n = 0;
  for (const std::vector<SampleRef>& group : refs)
    for (const SampleRef& r : group) {
      const int L = data.episodes[std::size_t(r.episode)].length();
      for (int h = 0; h < horizon; ++h) n += r.t + h < L ? 1 : 0;
    }
  return std::max(n, 1.0);
}

// Stage 1's auxiliary head: the next action's class (of the 8 primitives) from VL_sf
// (mean over its M tokens) and the state, by cross-entropy. It gives the slow system a direct
// gradient, where the DiT's reaches it only through its adaLN-gated cross-attention; it is
// not part of the model.
struct AuxHead {
  static constexpr int kHidden = 128;
  nn::Linear<float> fc1, fc2;
  nn::Activation<float> act;
  explicit AuxHead(int dim)
      : fc1(dim + fast::kStateDim, kHidden), fc2(kHidden, sim::kActionCount) {}
  void init(Rng& rng) {
    fc1.init(rng);
    fc2.init(rng);
  }
  void addParams(nn::ParamList<float>& out) {
    fc1.addParams("aux.fc1", out);
    fc2.addParams("aux.fc2", out);
  }
  // The mean cross-entropy over the W samples; adds gradScale x its gradient to dvl.
  double step(const Mat<float>& vl, const Mat<float>& states, int M,
              const std::vector<int>& targets, float gradScale, Mat<float>& dvl) {
    const int W = int(states.cols()), D = int(vl.rows());
    Mat<float> in(D + fast::kStateDim, W);
    for (int s = 0; s < W; ++s) in.col(s).head(D) = vl.middleCols(s * M, M).rowwise().mean();
    in.bottomRows(fast::kStateDim) = states;
    const Mat<float> logits = fc2.forward(act.forward(fc1.forward(in)));
    Mat<float> dlogits;
    const double ce = nn::softmaxCrossEntropy(logits, targets, &dlogits);
    const Mat<float> din = fc1.backward(act.backward(fc2.backward(dlogits * gradScale)));
    for (int s = 0; s < W; ++s) dvl.middleCols(s * M, M).colwise() += din.col(s).head(D) / float(M);
    return ce;
  }
};

struct StageRun {
  int stage;
  const StageConfig& sc;
  std::vector<int> episodeSet;
};

}  // namespace

TrainResult trainModel(const TrainData& data, const TrainConfig& config,
                       const TrainOptions& options) {
  const std::string& run = options.run_dir;
  const std::string configText = trainConfigJson(config);
  const std::string configFile = join(run, "train_config.json");
  const std::string ckptFile = join(run, "checkpoint.safetensors");
  const std::string modelFile = join(run, "model.safetensors");
  slow::checkConfig(config.model.slow, "train config: /model/slow");
  fast::checkConfig(config.model.fast, "train config: /model/fast");
  // Under mpirun -n R each rank takes its share of every batch (train_loop.h).
  if (config.stage1.steps > 0) checkBatchSplits(config.stage1.episodes, "/stage1/episodes");
  if (config.stage2.steps > 0) checkBatchSplits(config.stage2.episodes, "/stage2/episodes");

  // The run folder is rank 0's: it checks it and reads the checkpoint, for every rank.
  onRoot([&] { checkRunFolder(run, configText, options.resume); });
  std::optional<nn::SafetensorsData> saved = readCheckpointEverywhere(ckptFile, options.resume);

  const int E = config.episodes > 0 ? std::min<int>(config.episodes, int(data.episodes.size()))
                                    : int(data.episodes.size());
  std::vector<int> episodeSet(static_cast<std::size_t>(E));
  std::iota(episodeSet.begin(), episodeSet.end(), 0);

  std::optional<model::FsdModel> made;
  Checkpoint ck;
  worlds::CameraConfig camera;
  camera.width = camera.height = config.model.slow.image_size;
  bool needFrames = false;
  // Every rank makes the same model (and fails alike: one report, cluster::agree).
  onEveryRank([&] {
    made.emplace(config.init.empty()
                     ? model::FsdModel::initialized(config.model, data.vocab, config.seed)
                     : model::FsdModel::load(config.init));
    model::FsdModel& m = *made;
    if (!config.init.empty()) {
      if (model::configToJson(m.config()) != model::configToJson(config.model))
        throw Error("train config: /model: differs from the config of " + config.init +
                    " (a run from --init trains that model's sizes)");
      m.checkVocabulary(data.vocab, config.init, "the train data");
    }
    if (saved) {
      if (saved->metadata["fsdvln"] != kCheckpointSchema)
        throw Error(ckptFile + ": not a training checkpoint (" + kCheckpointSchema + ")");
      ck.stage = metaInt(*saved, "stage", ckptFile);
      ck.step = metaInt(*saved, "step", ckptFile);
      ck.normalization = fast::parseNormalization(saved->metadata["normalization"], ckptFile);
    } else {
      TrainData subset;
      // Statistics of the episodes trained on only.
      const TrainData* stats = &data;
      if (E < int(data.episodes.size())) {
        subset.episodes.assign(data.episodes.begin(), data.episodes.begin() + E);
        stats = &subset;
      }
      const std::string source = "train split" +
                                 (options.data_label.empty() ? "" : " of " + options.data_label) +
                                 ", " + std::to_string(E) + " episodes";
      // A model to start from keeps the statistics its weights were trained with.
      ck.normalization = config.init.empty() ? fitNormalization(*stats, source) : m.normalization;
    }
    m.normalization = ck.normalization;
    needFrames =
        (ck.stage == 1 && config.stage1.steps > 0) || (ck.stage <= 2 && config.stage2.steps > 0);
    if (needFrames) {
      checkFramesFit(data, episodeSet, camera.width);
    }
  });
  model::FsdModel& m = *made;

  const model::Config& mc = config.model;
  const int threads = std::max(1, options.threads);
  auto report = [&](const TrainStatus& s) {
    if (options.progress) options.progress(s);
  };
  int globalStep = 0;  // optimiser steps of the run so far, for stop_after and loss.csv
  const int steps1 = config.stage1.steps, steps2 = config.stage2.steps;
  if (ck.stage == 2)
    globalStep = steps1 + ck.step;
  else
    globalStep = ck.step;
  // Only rank 0 writes the run folder (loss.csv, checkpoints, the model).
  std::optional<LossLog> log;
  onRoot([&] {
    if (!options.resume) createRunFolder(run, configText);
    log.emplace(join(run, "loss.csv"), options.resume, ck.stage, globalStep);
  });
  double lastLoss = 0;
  double reduceSeconds = 0, trainSeconds = 0;  // for the figures of a run across ranks
  long long reduceSteps = 0, trainableFloats[3] = {0, 0, 0};
  const unsigned long long bytesBefore = cluster::bytesReduced();

  FrameStore frames;
  if (needFrames) {
    // Each rank renders its share of the episodes and receives the others'.
    frames = FrameStore::render(
        data, episodeSet, camera, threads,
        [&](long long d, long long t) {
          report({"frames", d, t, 0, 0});
        },
        true);
  }

  // params: what the optimiser trains; saveList: what a checkpoint holds (the whole network,
  // and stage 1's auxiliary head).
  auto runStage = [&](int stage, const StageConfig& sc, nn::ParamList<float> params,
                      const nn::ParamList<float>& saveList, auto& replicas, auto replicaParams,
                      auto forwardBackward) -> bool {
    nn::AdamW<float>::Config ac;
    ac.lr = sc.lr;
    ac.weightDecay = config.weightDecay();
    nn::AdamW<float> adam(params, ac);
    int start = 0;
    // The whole network was loaded before the stage (stage 2's VL_sf needs the weights
    // first); here only the optimiser's state.
    if (saved && ck.stage == stage && ck.step > 0) {
      loadTensors(*saved, ckptFile, params, &adam);
      start = ck.step;
    }
    std::vector<std::vector<float>> groupGrads(std::size_t(sc.episodes));
    std::vector<double> groupLosses(std::size_t(sc.episodes));
    const std::uint64_t stageSeed = mixSeed(config.seed, std::uint64_t(stage));
    // This rank's groups of every batch; the gradient summed over them and across the ranks.
    const GroupRange mine = groupShare(sc.episodes);
    GradientSum gradientSum(params);
    trainableFloats[stage] = gradientSum.trainableFloats();
    // A step's inputs: the whole batch's draw and mask count, this rank's groups made (every
    // draw a function of seed, stage, step and group, so the split changes none).
    struct Batch {
      std::vector<GroupBatch> groups;
      double norm = 1;
    };
    auto makeBatch = [&](int step) {
      Batch b;
      const auto refs =
          drawBatch(data, episodeSet, config, sc.episodes, sc.samples, stageSeed, step);
      b.groups.resize(std::size_t(sc.episodes));
      for (int g = mine.begin; g < mine.end; ++g)
        b.groups[std::size_t(g)] =
            makeGroup(data, refs[std::size_t(g)], config, m.normalization,
                      mixSeed(mixSeed(stageSeed, std::uint64_t(step)), 1000 + g), stage == 1);
      b.norm = maskCount(data, refs, mc.fast.horizon);
      return b;
    };
    std::optional<Batch> next;
    double windowLoss = 0;
    int windowSteps = 0;
    auto windowStart = Clock::now();
    const auto stageStart = Clock::now();
    auto account = [&](int done) {
      reduceSeconds += gradientSum.reduceSeconds();
      reduceSteps += done - start;
      trainSeconds += std::chrono::duration<double>(Clock::now() - stageStart).count();
    };
    for (int step = start; step < sc.steps; ++step) {
      const double lr = nn::warmupCosineLr(step, sc.warmup, sc.steps, sc.lr, sc.min_lr);
      const Batch batch = next ? std::move(*next) : makeBatch(step);
      next.reset();
      const double norm = batch.norm;
      std::vector<bool> synced(replicas.size(), false);
      forGroups(mine.count(), threads, [&](int j, int w) {
        const auto g = std::size_t(mine.begin + j);
        auto& rep = *replicas[std::size_t(w)];
        const nn::ParamList<float> rp = replicaParams(rep);
        if (!synced[std::size_t(w)]) {
          copyValues(params, rp);
          synced[std::size_t(w)] = true;
        }
        nn::zeroGrad(rp);
        groupLosses[g] = forwardBackward(rep, batch.groups[g], norm);
        gradsTo(rp, groupGrads[g]);
      });
      double loss = 0;
      for (int g = mine.begin; g < mine.end; ++g) loss += groupLosses[std::size_t(g)];
      // Summed across the ranks, the loss with the gradient; the next step's batch is drawn
      // and made while the network carries them.
      gradientSum.sum(groupGrads, mine, &loss, 1, [&] {
        if (cluster::distributed() && step + 1 < sc.steps) next = makeBatch(step + 1);
      });
      loss /= norm;
      // The same sum on every rank: every rank stops with it, said once.
      if (!std::isfinite(loss))
        throw cluster::AgreedError("stage " + std::to_string(stage) + " step " +
                                   std::to_string(step + 1) + ": the loss is not finite (" +
                                   fixed(loss, 6) + "); lower the learning rate");
      const double gnorm = nn::clipGradNorm(params, sc.clip);
      adam.step(lr);
      ++globalStep;
      windowLoss += loss;
      ++windowSteps;
      const int done = step + 1;
      if (done % config.log_every == 0 || done == sc.steps) {
        const double secs = std::chrono::duration<double>(Clock::now() - windowStart).count();
        const double rate = secs > 0 ? windowSteps * sc.batchSamples() / secs : 0;
        lastLoss = windowLoss / windowSteps;
        if (log) log->row(stage, globalStep, lastLoss, lr, gnorm, rate);
        const double total = std::chrono::duration<double>(Clock::now() - stageStart).count();
        report({"stage " + std::to_string(stage), done, sc.steps, lastLoss,
                total > 0 ? (done - start) * sc.batchSamples() / total : 0});
        windowLoss = 0;
        windowSteps = 0;
        windowStart = Clock::now();
      }
      const bool stopNow = options.stop_after > 0 && globalStep >= options.stop_after;
      if (done % config.checkpoint_every == 0 || done == sc.steps || stopNow) {
        Checkpoint c = ck;
        c.stage = stage;
        c.step = done;
        onRoot([&] {
          if (done == sc.steps) {
            // The stage boundary: the next stage starts with a fresh optimiser.
            c.stage = stage + 1;
            c.step = 0;
            saveCheckpoint(ckptFile, c, m.net.params(), nullptr, configText);
          } else {
            saveCheckpoint(ckptFile, c, saveList, &adam, configText);
          }
        });
        checkSameWeights(saveList,
                         "stage " + std::to_string(stage) + " step " + std::to_string(done));
      }
      if (stopNow) {
        account(done);
        return false;
      }
    }
    account(sc.steps);
    return true;
  };

  TrainResult result{m, 0, 0, false};

  bool finished = true;
  // ---- stage 1: end to end
  if (ck.stage == 1 && steps1 > 0) {
    // The auxiliary head trains with stage 1 only (docs/internals/train.md).
    AuxHead aux(mc.slow.dim);
    {
      Rng rng(mixSeed(config.seed, 0xA0C5));
      aux.init(rng);
    }
    nn::ParamList<float> all = m.net.params();
    if (config.aux_weight > 0) aux.addParams(all);
    if (saved) loadTensors(*saved, ckptFile, all, nullptr);
    struct Replica {
      model::FsdNet<float> net;
      AuxHead aux;
    };
    std::vector<std::unique_ptr<Replica>> replicas;
    for (int i = 0; i < threads; ++i)
      replicas.push_back(std::unique_ptr<Replica>(
          new Replica{model::FsdNet<float>(mc, int(data.vocab.size())), AuxHead(mc.slow.dim)}));
    for (auto& r : replicas) r->net.slow.setTokenValues(data.vocab.tokenValues());
    const int S = mc.slow.image_size, M = mc.slow.queries;
    const double batchSamples = config.stage1.batchSamples();
    finished = runStage(
        1, config.stage1, all, all, replicas,
        [&](Replica& r) {
          nn::ParamList<float> l = r.net.params();
          if (config.aux_weight > 0) r.aux.addParams(l);
          return l;
        },
        [&](Replica& r, const GroupBatch& g, double norm) {
          const int W = int(g.refs.size());
          Mat<float> images(3 * S * S, W);
          for (int s = 0; s < W; ++s)
            images.col(s) = slow::imageColumn<float>(
                frames.frame(g.refs[std::size_t(s)].episode, g.refs[std::size_t(s)].t), S);
          const Mat<float> vl =
              r.net.slow.forward({g.tokens}, images, std::vector<int>(std::size_t(W), 0));
          const Mat<float> pred = r.net.fast.forward(g.states, g.history, g.noisy, g.steps, vl,
                                                     nn::Layout::uniform(W, M));
          Mat<float> dpred;
          double loss = groupLoss(pred, g, norm, dpred);
          Mat<float> dvl = r.net.fast.backward(dpred).dcontext;
          if (config.aux_weight > 0) {
            const EpisodeSamples& e = data.episodes[std::size_t(g.refs[0].episode)];
            std::vector<int> targets;
            for (const SampleRef& ref : g.refs)
              targets.push_back(sim::actionId(e.actions[std::size_t(ref.t)]));
            // The batch's mean cross-entropy, in the units of the TW-MSE sum over its groups.
            const double scale = config.aux_weight * W / batchSamples * norm;
            loss += scale * r.aux.step(vl, g.states, M, targets, float(scale / norm), dvl);
          }
          r.net.slow.backward(dvl);
          return loss;
        });
    if (finished) {
      ck.stage = 2;
      ck.step = 0;
      saved.reset();
    }
  } else if (ck.stage == 1) {
    ck.stage = 2;  // no stage 1
  }
  // ---- stage 2: the slow system frozen, VL_sf cached, the fast system fine-tuned
  if (finished && ck.stage == 2 && steps2 > 0) {
    if (saved && ck.step == 0) loadTensors(*saved, ckptFile, m.net.params(), nullptr);
    nn::freezeByPrefix(m.net.params(), "slow");
    nn::LoraConfig lc;
    lc.rank = config.lora_rank;
    lc.alpha = 16;
    auto addAdapters = [&](fast::FastSystem<float>& f) {
      Rng rng(mixSeed(config.seed, 0x10AA));
      nn::addLora(f.dit.linears("fast.dit"), lc, rng);
    };
    if (config.stage2_lora) addAdapters(m.net.fast);
    if (saved && ck.step > 0) loadTensors(*saved, ckptFile, m.net.params(), nullptr);
    nn::ParamList<float> fastParams;
    m.net.fast.addParams("fast", fastParams);
    if (config.stage2_lora) nn::freezeAllButLora(fastParams);

    // VL_sf of every waypoint, once: the slow system's inference path, which training's
    // forward pass matches to float rounding. Each rank computes its share of the episodes
    // (i % R == r) and receives the others'.
    const int D = mc.slow.dim, M = mc.slow.queries;
    std::vector<Mat<float>> vlsf(data.episodes.size());
    const std::vector<long long> share = cluster::shareOf(E, cluster::rank(), cluster::size());
    const auto shareSize = static_cast<long long>(share.size());
    ParallelOptions po;
    po.threads = threads;
    po.progress = [&](long long done, long long) { report({"vlsf", done, shareSize, 0, 0}); };
    parallelEpisodes(shareSize, po, [&](int, long long j) {
      const int e = episodeSet[std::size_t(share[std::size_t(j)])];
      const EpisodeSamples& ep = data.episodes[std::size_t(e)];
      const slow::TextCache<float> text = m.net.slow.encodeText(ep.tokens);
      Mat<float> out(D, M * ep.length());
      for (int t = 0; t < ep.length(); ++t)
        out.middleCols(t * M, M) = m.net.slow.encodeFrame(text, frames.frame(e, t));
      vlsf[std::size_t(e)] = std::move(out);
    });
    if (cluster::distributed()) {
      auto cache = [&](long long i) -> Mat<float>& {
        return vlsf[std::size_t(episodeSet[std::size_t(i)])];
      };
      for (long long i = 0; i < E; ++i) {
        const int L = data.episodes[std::size_t(episodeSet[std::size_t(i)])].length();
        if (i % cluster::size() != cluster::rank()) cache(i).resize(D, M * L);
      }
      shareItems(
          E, [&](long long i) { return sizeof(float) * std::size_t(cache(i).size()); },
          [&](long long i) { return reinterpret_cast<char*>(cache(i).data()); });
    }
    report({"vlsf", shareSize, shareSize, 0, 0});
    frames = FrameStore();  // the frames are no longer needed: free their memory

    std::vector<std::unique_ptr<fast::FastSystem<float>>> replicas;
    for (int i = 0; i < threads; ++i) {
      replicas.push_back(std::make_unique<fast::FastSystem<float>>(mc.fast, D));
      if (config.stage2_lora) addAdapters(*replicas.back());
    }
    const nn::ParamList<float> whole = m.net.params();
    finished = runStage(
        2, config.stage2, fastParams, whole, replicas,
        [](fast::FastSystem<float>& f) {
          nn::ParamList<float> l;
          f.addParams("fast", l);
          return l;
        },
        [&](fast::FastSystem<float>& net, const GroupBatch& g, double norm) {
          const int W = int(g.refs.size());
          Mat<float> context(D, M * W);
          for (int s = 0; s < W; ++s)
            context.middleCols(s * M, M) =
                vlsf[std::size_t(g.refs[std::size_t(s)].episode)].middleCols(
                    g.context_t[std::size_t(s)] * M, M);
          const Mat<float> pred = net.forward(g.states, g.history, g.noisy, g.steps, context,
                                              nn::Layout::uniform(W, M));
          Mat<float> dpred;
          const double loss = groupLoss(pred, g, norm, dpred);
          net.backward(dpred);
          return loss;
        });
    if (finished) ck.stage = 3;
    if (config.stage2_lora) nn::mergeLora(m.net.fast.dit.linears("fast.dit"));
  } else if (finished && ck.stage == 2) {
    ck.stage = 3;
  }
  nn::freezeByPrefix(m.net.params(), "", false);

  result.steps = globalStep;
  result.final_loss = lastLoss;
  result.finished = finished && ck.stage == 3;
  result.ranks = cluster::size();
  result.stage1_floats = trainableFloats[1];
  result.stage2_floats = trainableFloats[2];
  if (reduceSteps > 0) {
    result.step_s = trainSeconds / double(reduceSteps);
    result.reduce_s = reduceSeconds / double(reduceSteps);
    result.reduced_bytes = double(cluster::bytesReduced() - bytesBefore) / double(reduceSteps);
  }
  if (result.finished) {
    json::Json prov = json::Json::object();
    prov["made_by"] = "fsdvln train";
    prov["data"] = options.data_label;
    prov["train_sha256"] = data.train_sha256;
    prov["vocab_sha256"] = data.vocab_sha256;
    prov["episodes"] = E;
    prov["preset"] = config.preset;
    prov["seed"] = config.seed;
    prov["loss"] = toString(config.loss);
    prov["stage1_steps"] = steps1;
    prov["stage2_steps"] = steps2;
    prov["stage2_lora"] = config.stage2_lora;
    if (config.stage2_stale_rate > 0) {
      prov["stage2_stale_rate"] = config.stage2_stale_rate;
      prov["stage2_stale_steps"] = config.stage2_stale_steps;
    }
    if (!config.init.empty()) {
      prov["init"] = config.init;
      prov["init_sha256"] = sha256File(config.init);
      prov["init_provenance"] = json::parse(m.provenance, config.init);
    }
    prov["train_config"] = json::parse(configText, configFile);
    m.provenance = prov.dump();
  }
  onRoot([&] {
    if (!result.finished) return;
    m.save(modelFile);
    fs::remove(ckptFile);
  });
  result.model = m;
  return result;
}

TrainConfig withInit(TrainConfig config, const std::string& path) {
  config.model = model::FsdModel::load(path).config();
  config.init = path;
  return config;
}

namespace {
std::map<std::string, TrainerFn>& trainers() {
  static std::map<std::string, TrainerFn> t;
  return t;
}
}  // namespace

bool registerTrainer(const std::string& name, TrainerFn trainer) {
  if (!trainers().emplace(name, std::move(trainer)).second)
    throw Error("trainer '" + name + "' registered twice");
  return true;
}

const TrainerFn& requireTrainer(const std::string& name) {
  const auto it = trainers().find(name);
  if (it == trainers().end()) {
    std::string names;
    for (const auto& n : trainerNames()) names += (names.empty() ? "" : ", ") + n;
    throw Error("no trainable policy '" + name + "' (registered: " + names + ")");
  }
  return it->second;
}

std::vector<std::string> trainerNames() {
  std::vector<std::string> out;
  for (const auto& [name, fn] : trainers()) out.push_back(name);
  return out;
}

namespace {
const bool kFsdTrainer = registerTrainer(
    "fsd", [](const TrainData& data, const TrainConfig& config, const TrainOptions& options) {
      if (config.baseline)
        throw Error(std::string("train config: /baseline: the config of baseline '") +
                    baselines::toString(config.baseline->kind) + "', not of fsd");
      const TrainResult r = trainModel(data, config, options);
      return TrainOutcome{r.steps,  r.final_loss, r.finished,     r.ranks,
                          r.step_s, r.reduce_s,   r.reduced_bytes};
    });
const bool kBaselineTrainers = registerBaselineTrainers();
}  // namespace

}  // namespace fsd::agent::train
