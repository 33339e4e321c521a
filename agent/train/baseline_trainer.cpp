#include "agent/train/baseline_trainer.h"

#include <cmath>
#include <filesystem>
#include <memory>
#include <numeric>

#include "agent/train/frames.h"
#include "agent/train/train_loop.h"
#include "core/cluster.h"
#include "core/error.h"
#include "core/json_reader.h"
#include "core/random.h"
#include "core/sha256.h"
#include "core/text.h"

namespace fsd::agent::train {

namespace fs = std::filesystem;
using baselines::BaselineModel;
using baselines::Kind;
using nn::Mat;

namespace {

// One group's inputs: an episode's waypoints (reactive: drawn ones; recurrent: all of them).
struct Group {
  int episode = 0;
  std::vector<int> ts;
  std::vector<int> tokens;
  std::vector<int> targets;
  std::vector<float> weights;  // per waypoint, of the loss
};

// The loss's weight of a target primitive: the emphasis fsd's draw gives stops and turns.
float targetWeight(const TrainConfig& c, sim::Action a) {
  if (a == sim::Action::Stop) return float(c.stop_weight);
  if (a == sim::Action::TurnLeft || a == sim::Action::TurnRight) return float(c.turn_weight);
  return 1.f;
}

// sum_c w_c * -log softmax(logits_c)[target_c]; dlogits gets w_c (p_c - onehot) / norm.
double weightedCrossEntropy(const Mat<float>& logits, const Group& g, double norm,
                            Mat<float>& dlogits) {
  dlogits.resize(logits.rows(), logits.cols());
  double loss = 0;
  for (Eigen::Index c = 0; c < logits.cols(); ++c) {
    const float top = logits.col(c).maxCoeff();
    Eigen::VectorXf p = (logits.col(c).array() - top).exp();
    const float sum = p.sum();
    p /= sum;
    const int y = g.targets[std::size_t(c)];
    const double w = g.weights[std::size_t(c)];
    loss += w * -(double(logits(y, c) - top) - std::log(double(sum)));
    p(y) -= 1;
    dlogits.col(c) = p * float(w / norm);
  }
  return loss;
}

std::string provenanceOf(const TrainData& data, const TrainConfig& config,
                         const TrainOptions& options, int episodes, const std::string& configText,
                         const std::string& configFile) {
  json::Json prov = json::Json::object();
  prov["made_by"] = "fsdvln train";
  prov["policy"] = config.policy();
  prov["data"] = options.data_label;
  prov["train_sha256"] = data.train_sha256;
  prov["vocab_sha256"] = data.vocab_sha256;
  prov["episodes"] = episodes;
  prov["preset"] = config.preset;
  prov["seed"] = config.seed;
  prov["steps"] = config.stage1.steps;
  prov["train_config"] = json::parse(configText, configFile);
  return prov.dump();
}

}  // namespace

BaselineTrainResult trainBaseline(const TrainData& data, const TrainConfig& config,
                                  const TrainOptions& options) {
  if (!config.baseline) throw Error("train config: /baseline: missing (not a baseline's config)");
  const baselines::Config& bc = *config.baseline;
  baselines::checkConfig(bc, "train config: /baseline");
  const std::string& run = options.run_dir;
  const std::string configText = trainConfigJson(config);
  const std::string configFile = join(run, "train_config.json");
  const std::string ckptFile = join(run, "checkpoint.safetensors");
  const std::string modelFile = join(run, "model.safetensors");
  const StageConfig& sc = config.stage1;
  const bool learns = bc.kind != Kind::Random && sc.steps > 0;
  // Under mpirun -n R each rank takes its share of every batch (train_loop.h); rank 0 alone
  // checks and writes the run folder and reads its checkpoint, for every rank.
  if (learns) checkBatchSplits(sc.episodes, "/stage1/episodes");
  onRoot([&] { checkRunFolder(run, configText, options.resume); });
  std::optional<nn::SafetensorsData> saved = readCheckpointEverywhere(ckptFile, options.resume);

  const int E = config.episodes > 0 ? std::min<int>(config.episodes, int(data.episodes.size()))
                                    : int(data.episodes.size());
  if (E == 0) throw Error("train data: no episodes");
  std::vector<int> episodeSet(static_cast<std::size_t>(E));
  std::iota(episodeSet.begin(), episodeSet.end(), 0);
  auto report = [&](const TrainStatus& s) {
    if (options.progress) options.progress(s);
  };

  BaselineModel m = BaselineModel::initialized(bc, data.vocab, config.seed);
  Checkpoint ck;
  const int S = bc.imageSize();
  onEveryRank([&] {
    if (saved) {
      if (saved->metadata["fsdvln"] != kCheckpointSchema)
        throw Error(ckptFile + ": not a training checkpoint (" + kCheckpointSchema + ")");
      ck.step = metaInt(*saved, "step", ckptFile);
      ck.normalization = fast::parseNormalization(saved->metadata["normalization"], ckptFile);
    } else {
      TrainData subset;
      subset.episodes.assign(data.episodes.begin(), data.episodes.begin() + E);
      ck.normalization = fitNormalization(
          subset, "train split" + (options.data_label.empty() ? "" : " of " + options.data_label) +
                      ", " + std::to_string(E) + " episodes");
    }
    m.normalization = ck.normalization;
    if (learns) checkFramesFit(data, episodeSet, S);
  });
  std::optional<LossLog> log;
  onRoot([&] {
    if (!options.resume) createRunFolder(run, configText);
    log.emplace(join(run, "loss.csv"), options.resume, 1, ck.step);
  });

  BaselineTrainResult result;
  if (bc.kind == Kind::Random) {
    long long stops = 0, actions = 0;
    for (int e : episodeSet)
      for (sim::Action a : data.episodes[std::size_t(e)].actions) {
        ++actions;
        stops += a == sim::Action::Stop ? 1 : 0;
      }
    m.setStopProbability(double(stops) / double(std::max(1LL, actions)));
  }

  double lastLoss = 0;
  int step = ck.step;
  if (learns) {
    worlds::CameraConfig camera;
    camera.width = camera.height = S;
    // Each rank renders its share of the episodes and receives the others'.
    const FrameStore frames = FrameStore::render(
        data, episodeSet, camera, std::max(1, options.threads),
        [&](long long d, long long t) {
          report({"frames", d, t, 0, 0});
        },
        true);
    const int threads = std::max(1, options.threads);
    const nn::ParamList<float> params = m.params();
    nn::AdamW<float>::Config ac;
    ac.lr = sc.lr;
    ac.weightDecay = config.weightDecay();
    nn::AdamW<float> adam(params, ac);
    if (saved) loadTensors(*saved, ckptFile, params, &adam);
    std::vector<std::unique_ptr<BaselineModel>> replicas;
    for (int i = 0; i < threads; ++i) replicas.push_back(std::make_unique<BaselineModel>(m));
    const bool recurrent = baselines::isRecurrent(bc.kind);
    const std::uint64_t stageSeed = mixSeed(config.seed, 1);
    std::vector<std::vector<float>> groupGrads(std::size_t(sc.episodes));
    std::vector<double> groupLosses(std::size_t(sc.episodes));
    const GroupRange mine = groupShare(sc.episodes);
    GradientSum gradientSum(params);
    const int start = step;
    double windowLoss = 0;
    int windowSteps = 0;
    long long windowSamples = 0, runSamples = 0;
    auto windowStart = Clock::now();
    const auto runStart = Clock::now();
    const unsigned long long bytesBefore = cluster::bytesReduced();
    for (; step < sc.steps; ++step) {
      const double lr = nn::warmupCosineLr(step, sc.warmup, sc.steps, sc.lr, sc.min_lr);
      const auto refs = drawBatch(data, episodeSet, config, sc.episodes, recurrent ? 1 : sc.samples,
                                  stageSeed, step);
      std::vector<Group> groups(std::size_t(sc.episodes));
      double norm = 0;
      for (int g = 0; g < sc.episodes; ++g) {
        Group& gr = groups[std::size_t(g)];
        gr.episode = refs[std::size_t(g)][0].episode;
        const EpisodeSamples& e = data.episodes[std::size_t(gr.episode)];
        Rng rng(mixSeed(mixSeed(stageSeed, std::uint64_t(step)), 1000 + g));
        gr.tokens = dropWords(e.tokens, config.unk_rate, rng);
        if (recurrent) {
          for (int t = 0; t < e.length(); ++t) gr.ts.push_back(t);
        } else {
          for (const SampleRef& r : refs[std::size_t(g)]) gr.ts.push_back(r.t);
        }
        for (int t : gr.ts) {
          const sim::Action a = e.actions[std::size_t(t)];
          gr.targets.push_back(sim::actionId(a));
          // The reactive draw already weighs stops and turns up; the recurrent loss does here.
          gr.weights.push_back(recurrent ? targetWeight(config, a) : 1.f);
          norm += gr.weights.back();
        }
      }
      norm = std::max(norm, 1e-9);
      std::vector<bool> synced(replicas.size(), false);
      forGroups(mine.count(), threads, [&](int j, int w) {
        const int g = mine.begin + j;
        BaselineModel& rep = *replicas[std::size_t(w)];
        const nn::ParamList<float> rp = rep.params();
        if (!synced[std::size_t(w)]) {
          copyValues(params, rp);
          synced[std::size_t(w)] = true;
        }
        nn::zeroGrad(rp);
        const Group& gr = groups[std::size_t(g)];
        const EpisodeSamples& e = data.episodes[std::size_t(gr.episode)];
        const int W = int(gr.ts.size());
        Mat<float> images(3 * S * S, W), states(fast::kStateDim, W);
        for (int s = 0; s < W; ++s) {
          const int t = gr.ts[std::size_t(s)];
          images.col(s) = slow::imageColumn<float>(frames.frame(gr.episode, t), S);
          m.normalization.state.normalize(e.states[std::size_t(t)].data(), states.col(s).data());
        }
        Mat<float> logits, dlogits;
        if (recurrent) {
          baselines::EpisodeInputs<float> in;
          in.tokens = gr.tokens;
          in.images = std::move(images);
          in.states = std::move(states);
          for (int t = 0; t < W; ++t)
            in.previous.push_back(t == 0 ? baselines::kStartAction
                                         : sim::actionId(e.actions[std::size_t(t - 1)]));
          logits = rep.recurrent->forward(in);
          groupLosses[std::size_t(g)] = weightedCrossEntropy(logits, gr, norm, dlogits);
          rep.recurrent->backward(dlogits);
        } else {
          logits = rep.reactive->forward(gr.tokens, images, states);
          groupLosses[std::size_t(g)] = weightedCrossEntropy(logits, gr, norm, dlogits);
          rep.reactive->backward(dlogits);
        }
        gradsTo(rp, groupGrads[std::size_t(g)]);
      });
      double loss = 0;
      long long samples = 0;
      for (int g = mine.begin; g < mine.end; ++g) loss += groupLosses[std::size_t(g)];
      for (int g = 0; g < sc.episodes; ++g) samples += (long long)groups[std::size_t(g)].ts.size();
      // Summed across the ranks, the loss with the gradient.
      gradientSum.sum(groupGrads, mine, &loss, 1, {});
      loss /= norm;
      // The same sum on every rank: every rank stops with it, said once.
      if (!std::isfinite(loss))
        throw cluster::AgreedError("step " + std::to_string(step + 1) +
                                   ": the loss is not finite (" + fixed(loss, 6) +
                                   "); lower the learning rate");
      const double gnorm = nn::clipGradNorm(params, sc.clip);
      adam.step(lr);
      windowLoss += loss;
      ++windowSteps;
      windowSamples += samples;
      runSamples += samples;
      const int done = step + 1;
      if (done % config.log_every == 0 || done == sc.steps) {
        const double secs = std::chrono::duration<double>(Clock::now() - windowStart).count();
        lastLoss = windowLoss / windowSteps;
        if (log)
          log->row(1, done, lastLoss, lr, gnorm, secs > 0 ? double(windowSamples) / secs : 0);
        const double total = std::chrono::duration<double>(Clock::now() - runStart).count();
        report({"stage 1", done, sc.steps, lastLoss, total > 0 ? double(runSamples) / total : 0});
        windowLoss = 0;
        windowSteps = 0;
        windowSamples = 0;
        windowStart = Clock::now();
      }
      const bool stopNow = options.stop_after > 0 && done >= options.stop_after;
      if (done % config.checkpoint_every == 0 || stopNow) {
        Checkpoint c = ck;
        c.stage = 1;
        c.step = done;
        onRoot([&] { saveCheckpoint(ckptFile, c, params, &adam, configText); });
        checkSameWeights(params, "step " + std::to_string(done));
      }
      if (stopNow || done == sc.steps) {
        result.ranks = cluster::size();
        const double secs = std::chrono::duration<double>(Clock::now() - runStart).count();
        result.step_s = secs / double(done - start);
        result.reduce_s = gradientSum.reduceSeconds() / double(done - start);
        result.reduced_bytes = double(cluster::bytesReduced() - bytesBefore) / double(done - start);
      }
      if (stopNow && done < sc.steps) {
        result.steps = done;
        result.final_loss = lastLoss;
        return result;
      }
    }
  }
  m.provenance = provenanceOf(data, config, options, E, configText, configFile);
  onRoot([&] {
    m.save(modelFile);
    fs::remove(ckptFile);
  });
  result.steps = learns ? sc.steps : 0;
  result.final_loss = lastLoss;
  result.finished = true;
  result.model = std::move(m);
  return result;
}

namespace {

TrainerFn baselineTrainer(Kind kind) {
  return [kind](const TrainData& data, const TrainConfig& config, const TrainOptions& options) {
    if (!config.baseline || config.baseline->kind != kind)
      throw Error(
          std::string("train config: /baseline/policy: expected \"") + baselines::toString(kind) +
          "\" (fsdvln train --model " + baselines::toString(kind) + "), got " +
          (config.baseline ? std::string("\"") + baselines::toString(config.baseline->kind) + "\""
                           : std::string("no baseline (an fsd config)")));
    const BaselineTrainResult r = trainBaseline(data, config, options);
    return TrainOutcome{r.steps,  r.final_loss, r.finished,     r.ranks,
                        r.step_s, r.reduce_s,   r.reduced_bytes};
  };
}

}  // namespace

bool registerBaselineTrainers() {
  for (Kind k : {Kind::Random, Kind::Reactive, Kind::Seq2Seq, Kind::Cma})
    registerTrainer(baselines::toString(k), baselineTrainer(k));
  return true;
}

}  // namespace fsd::agent::train
