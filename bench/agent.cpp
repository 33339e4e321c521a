// `fsdvln bench agent`: the FSD-VLN agent's costs on one core, as the synchronous policy pays
// them — agent.text_ms (the instruction, once per episode: text encoder and the fusion blocks'
// text keys/values), agent.frame_ms (rendering one frame at the model's input size, apart from
// the model), agent.slow_ms (one frame through the slow system, text cached), agent.fast_ms (one
// fast-system call: a new VL_sf's keys/values, then K denoising passes for H actions) and
// agent.fast_cached_ms (the same call with the VL_sf of the previous one). Each figure at the
// default sizes, then at width 256 with 6 DiT blocks (MLP 1024) beside nn.dit_infer_ms.
//
// Then the dual-system runtime on the shipped model: agent.lockstep_decision_ms and
// agent.async_decision_ms (without and with fresh), the mean per-action decision latency over
// the first 24 val_unseen episodes (bench/episodes), median and p95 beside it; and
// agent.eval_min_per_1000, the wall time of `fsdvln eval` (fsd lockstep, frames, 2 threads) over
// those episodes, per 1,000 episodes, with the mean steps per episode.
//
// The model is untrained, with the DiT's adaLN modulation randomised instead of zero so that
// every block does the work a trained one does; the instruction is a 119-token data set
// instruction (docs/internals/instructions.md, sample 12); frames are 32 views of a loop through
// the downtown example city.
#include <unistd.h>

#include <Eigen/Core>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>

#include "agent/eval/evaluation.h"
#include "agent/fast/state.h"
#include "agent/model/fsd_model.h"
#include "agent/runtime/dual_system.h"
#include "agent/runtime/environment.h"
#include "bench/suite.h"
#include "core/random.h"
#include "core/stats.h"
#include "render/gl_context.h"
#include "render/scene_renderer.h"
#include "sim/episode.h"
#include "worlds/world_json.h"

namespace fsd::bench {
namespace {

namespace fast = agent::fast;
namespace slow = agent::slow;

const char* const kInstruction =
    "First, lift off and climb to about 35 metres. Next, turn sharply left. After that, continue "
    "for about 15 metres to the very tall purple domed building with many black windows to your "
    "left and swing right. Then keep going for about 20 metres to the black cylindrical building "
    "with many black windows on the right and veer a little to the right. Next, continue "
    "straight for about 55 metres to the tall blue building with many black windows ahead and "
    "turn right. Finally, carry on for about 20 metres and hover beside the very tall white "
    "cylindrical tower with a spire and many black windows.";

constexpr int kFrames = 32;

const BenchWorld& downtownOrFirst(const std::vector<BenchWorld>& worlds) {
  for (const BenchWorld& w : worlds)
    if (w.name == "downtown") return w;
  return worlds.front();
}

// The frames at the model's input size, and what rendering one costs.
std::vector<cv::Mat> renderFrames(const BenchWorld& bw, int size, const BenchOptions& options,
                                  std::vector<BenchResult>& out) {
  auto context = render::GlContext::create();
  render::SceneRenderer renderer(bw.world);
  worlds::CameraConfig cc;
  cc.width = cc.height = size;
  const worlds::Camera camera(cc);
  std::vector<cv::Mat> frames(kFrames);
  for (int i = 0; i < kFrames; ++i) {
    renderer.render(camera, flightPose(bw.world.bounds, i, kFrames), frames[std::size_t(i)]);
  }
  cv::Mat rgb;
  int i = 0;
  const int repeats = options.repeatsOr(201);
  const auto ms = timeRepeats(repeats, [&] {
    renderer.render(camera, flightPose(bw.world.bounds, i++ % kFrames, kFrames), rgb);
  });
  out.push_back({"agent.frame_ms",
                 median(ms),
                 "ms",
                 repeats,
                 {param("world", bw.name), param("size", std::vector<long long>{size, size}),
                  param("lp_threads", render::llvmpipeThreads()), param("readback", "included")}});
  return frames;
}

// Where the UAV is after a few moves with a turn, so that the state and the N history slots
// hold what they hold in flight.
fast::ProgressTracker flownTracker() {
  fast::ProgressTracker t;
  fast::UavPose p{{0, 0, 2}, 0, 2};
  t.reset(p);
  const sim::Action moves[] = {sim::Action::Ascend,   sim::Action::Ascend,   sim::Action::Forward9,
                               sim::Action::Forward9, sim::Action::TurnLeft, sim::Action::TurnLeft,
                               sim::Action::Forward6, sim::Action::Forward3, sim::Action::TurnRight,
                               sim::Action::Forward9};
  for (sim::Action a : moves) {
    if (a == sim::Action::Ascend) p.position.z += 3;
    if (a == sim::Action::TurnLeft) p.yaw_rad += worlds::degToRad(30);
    if (a == sim::Action::TurnRight) p.yaw_rad -= worlds::degToRad(30);
    const double f = a == sim::Action::Forward3   ? 3
                     : a == sim::Action::Forward6 ? 6
                     : a == sim::Action::Forward9 ? 9
                                                  : 0;
    p.position.x += f * std::cos(p.yaw_rad);
    p.position.y += f * std::sin(p.yaw_rad);
    p.altitude_m = p.position.z;
    t.update(a, p);
  }
  return t;
}

void benchModel(const std::string& sizes, const agent::model::Config& config,
                const std::vector<cv::Mat>& frames, const BenchOptions& options,
                std::vector<BenchResult>& out) {
  using agent::model::FsdModel;
  FsdModel m = FsdModel::initialized(config, instructions::Tokenizer::build({kInstruction}), 1);
  nn::Rng rng(2);
  m.net.init(rng, /*zeroModulation=*/false);
  const auto& sc = m.config().slow;
  const auto& fc = m.config().fast;
  const std::vector<int> ids = m.tokenize(kInstruction);
  const std::vector<BenchParam> common = {
      param("sizes", sizes),
      param("slow_dim", sc.dim),
      param("fast_dim", fc.dim),
      param("dit_blocks", fc.blocks),
      param("params", static_cast<long long>(m.parameterCount())),
      param("threads", 1)};
  const auto result = [&](const char* name, const std::vector<double>& ms,
                          const std::vector<double>& cpu, std::vector<BenchParam> extra) {
    std::vector<BenchParam> params = common;
    for (BenchParam& p : extra) params.push_back(std::move(p));
    params.push_back(param("cpu_ms", median(cpu)));
    out.push_back({name, median(ms), "ms", int(ms.size()), params});
  };
  std::vector<double> cpu;

  slow::TextCache<float> text;
  const auto textMs = timeRepeatsCpu(
      options.repeatsOr(51), [&] { text = m.net.slow.encodeText(ids); }, cpu);
  result("agent.text_ms", textMs, cpu, {param("text_tokens", int(ids.size()))});

  const auto view = [&](int i) {
    const cv::Mat& f = frames[std::size_t(i % kFrames)];
    return slow::RgbView{f.data, f.cols, f.rows, long(f.step)};
  };
  int i = 0;
  nn::Mat<float> vl;
  const int repeats = options.repeatsOr(201);
  const auto slowMs = timeRepeatsCpu(
      repeats, [&] { vl = m.net.slow.encodeFrame(text, view(i++)); }, cpu);
  result("agent.slow_ms", slowMs, cpu,
         {param("size", std::vector<long long>{sc.image_size, sc.image_size}),
          param("tokens", sc.queries + (sc.image_size / sc.patch) * (sc.image_size / sc.patch)),
          param("text", "cached")});

  std::vector<nn::Mat<float>> contexts;
  for (int f = 0; f < kFrames; ++f) contexts.push_back(m.net.slow.encodeFrame(text, view(f)));
  const fast::ProgressTracker tracker = flownTracker();
  fast::FastInference fast = m.fastInference();
  std::uint64_t version = 0;
  const auto call = [&] {
    fast.setContext(contexts[std::size_t(version % kFrames)], version + 1);
    ++version;
    fast.sample(tracker.features(), tracker.actions(), mixSeed(1, version));
  };
  call();  // warm-up: first-touch allocations
  const auto fastMs = timeRepeatsCpu(repeats, call, cpu);
  const std::vector<BenchParam> fastParams = {
      param("K", fc.diffusion.sample_steps), param("H", fc.horizon),
      param("tokens", 1 + fc.history + fc.horizon), param("context_tokens", sc.queries)};
  std::vector<BenchParam> p = fastParams;
  p.push_back(param("context", "a new VL_sf every call"));
  result("agent.fast_ms", fastMs, cpu, p);
  const auto cachedMs = timeRepeatsCpu(
      repeats, [&] { fast.sample(tracker.features(), tracker.actions(), mixSeed(1, ++version)); },
      cpu);
  p = fastParams;
  p.push_back(param("context", "keys/values of the previous call"));
  result("agent.fast_cached_ms", cachedMs, cpu, p);
}

// The dual-system runtime on the shipped model over bench/episodes/val_unseen_24.jsonl (the
// data set's first 24 val_unseen episodes): per-action decision latency, lockstep beside async.
void benchRuntime(const BenchOptions& options, std::vector<BenchResult>& out) {
  const std::string modelFile = repositoryFile("models/fsd-default.safetensors");
  const std::string episodeFile = repositoryFile("bench/episodes/val_unseen_24.jsonl");
  auto model =
      std::make_shared<const agent::model::FsdModel>(agent::model::FsdModel::load(modelFile));
  std::vector<sim::Episode> episodes = sim::loadEpisodes(episodeFile);
  if (options.quick) episodes.resize(std::min<std::size_t>(episodes.size(), 3));
  const auto fly = [&](const agent::DualSystemConfig& c, const char* name) {
    std::vector<double> perAction;
    std::map<std::string, std::unique_ptr<agent::Environment>> envs;
    for (std::size_t i = 0; i < episodes.size(); ++i) {
      auto& env = envs[episodes[i].world_path];
      if (!env)
        env = std::make_unique<agent::Environment>(worlds::loadWorld(episodes[i].world_path));
      agent::DualSystemConfig ci = c;
      ci.seed = mixSeed(0, i);
      const agent::RunResult r =
          agent::runDualSystem(*env, model, sim::resolveEpisode(episodes[i], {}), ci);
      const std::vector<double> ms = agent::measuredDecisionMs(r, c.mode);
      perAction.insert(perAction.end(), ms.begin(), ms.end());
    }
    double sum = 0;
    for (double x : perAction) sum += x;
    const double p95 = nearestRankQuantile(perAction, 0.95);
    std::vector<BenchParam> params = {param("statistic", "mean per action"),
                                      param("median", median(perAction)),
                                      param("p95", p95),
                                      param("episodes", static_cast<long long>(episodes.size())),
                                      param("model", "models/fsd-default.safetensors"),
                                      param("lp_threads", render::llvmpipeThreads())};
    if (c.mode == agent::DualMode::Async) {
      params.push_back(param("fresh", c.fresh ? "yes" : "no"));
      params.push_back(param("time_scale", c.time_scale));
    }
    out.push_back({name, perAction.empty() ? 0 : sum / double(perAction.size()), "ms",
                   int(perAction.size()), params});
  };
  agent::DualSystemConfig c;
  fly(c, "agent.lockstep_decision_ms");
  c.mode = agent::DualMode::Async;
  fly(c, "agent.async_decision_ms");
  c.fresh = true;
  fly(c, "agent.async_decision_ms");
}

// `fsdvln eval` of the shipped model in lockstep with frames on 2 threads, as a user runs it
// (environments and the model loaded inside the timing): minutes per 1,000 episodes.
void benchEval(const BenchOptions& options, std::vector<BenchResult>& out) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() /
                       ("fsdvln-bench-eval-" + std::to_string(static_cast<long long>(getpid())));
  agent::eval::EvalConfig c;
  c.data = repositoryFile("bench/episodes/val_unseen_24.jsonl");
  c.policy = "fsd";
  c.model = repositoryFile("models/fsd-default.safetensors");
  c.threads = 2;
  if (options.quick) c.limit = 3;
  c.out = (dir / "eval").string();
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto t0 = std::chrono::steady_clock::now();
  const agent::eval::EvalReport r = agent::eval::evaluate(c);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fs::remove_all(dir);
  out.push_back({"agent.eval_min_per_1000",
                 s / double(r.episodes) * 1000 / 60,
                 "min",
                 1,
                 {param("episodes", r.episodes), param("steps_mean", r.aggregate.steps),
                  param("threads", 2LL), param("mode", "lockstep"), param("frames", "yes"),
                  param("model", "models/fsd-default.safetensors"),
                  param("lp_threads", render::llvmpipeThreads())}});
}

std::vector<BenchResult> benchAgent(const BenchOptions& options) {
  Eigen::setNbThreads(1);
  std::vector<BenchResult> out;
  const agent::model::Config defaults;
  const std::vector<BenchWorld> worlds = exampleBenchWorlds({}, false, "agent");
  const std::vector<cv::Mat> frames =
      renderFrames(downtownOrFirst(worlds), defaults.slow.image_size, options, out);
  benchModel("default", defaults, frames, options, out);
  agent::model::Config wide;
  wide.slow.dim = 256;
  wide.slow.mlp_hidden = 1024;
  wide.fast.dim = 256;
  wide.fast.blocks = 6;
  wide.fast.mlp_hidden = 1024;
  benchModel("width 256, 6 DiT blocks, MLP 1024", wide, frames, options, out);
  benchRuntime(options, out);
  benchEval(options, out);
  return out;
}

}  // namespace

FSDVLN_BENCH_SUITE(50, "agent",
                   "The FSD-VLN agent on one core: text, frame, slow and fast system ms per call",
                   benchAgent);

}  // namespace fsd::bench
