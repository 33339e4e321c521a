// `fsdvln bench nn`: the neural core's speed on one core. nn.train_gflops is the training
// throughput of a DiT-shaped stack (forward + backward + AdamW, counting 2 x multiply-adds of
// the matrix products); nn.dit_infer_ms is one fast-system inference call (K denoising passes
// with the context's keys/values computed once), nn.dit_infer_cached_ms the same with the keys
// and values kept from the previous call, nn.dit_infer_bf16_ms with bfloat16 weight products.
#include "agent/nn/nn.h"

#include <Eigen/Core>
#include <algorithm>

#include "bench/suite.h"

namespace fsd::bench {
namespace {

struct TrainShape {
  int dim = 256, heads = 4, blocks = 6, mlpHidden = 1024, contextDim = 256, outDim = 4;
  int batch = 32, tokens = 6, contextTokens = 96;
};

// Multiply-adds x 2 of every matrix product in one forward pass; training is 3x that (each
// product has two in the backward pass: input and weight gradients).
double forwardFlops(const TrainShape& s, int freqDim) {
  const double B = s.batch, N = s.tokens, C = s.contextTokens, d = s.dim;
  double f = B * (freqDim * d + d * d);  // timestep embedder
  for (int b = 0; b < s.blocks; ++b) {
    const bool cross = b % 2 == 0;
    const double keys = cross ? C : N, kvIn = cross ? s.contextDim : d;
    f += B * d * 6 * d;                // adaLN modulation
    f += 2 * B * N * d * d;            // q, o
    f += 2 * B * keys * kvIn * d;      // k, v
    f += 2 * B * N * keys * d;         // scores and weighted values
    f += 2 * B * N * d * s.mlpHidden;  // fc1, fc2
  }
  f += B * d * 2 * d + B * N * d * s.outDim;  // final layer
  return 2 * f;
}

BenchResult benchTrain(const BenchOptions& options) {
  TrainShape s;
  if (options.quick) s.batch = 4;
  nn::DiT<float>::Config c;
  c.dim = s.dim;
  c.heads = s.heads;
  c.blocks = s.blocks;
  c.mlpHidden = s.mlpHidden;
  c.contextDim = s.contextDim;
  c.outDim = s.outDim;
  nn::DiT<float> dit(c);
  nn::Rng rng(1);
  dit.init(rng, false);
  const nn::ParamList<float> params = dit.params();
  nn::AdamW<float> opt(params, {});
  const nn::Layout lx = nn::Layout::uniform(s.batch, s.tokens);
  const nn::Layout lc = nn::Layout::uniform(s.batch, s.contextTokens);
  const nn::Mat<float> x = nn::Mat<float>::Random(s.dim, lx.tokens());
  const nn::Mat<float> ctx = nn::Mat<float>::Random(s.contextDim, lc.tokens());
  const nn::Mat<float> target = nn::Mat<float>::Random(s.outDim, lx.tokens());
  std::vector<float> steps(std::size_t(s.batch));
  for (int i = 0; i < s.batch; ++i) steps[std::size_t(i)] = float(i % 4);
  auto step = [&] {
    nn::zeroGrad(params);
    nn::Mat<float> dpred;
    nn::mseLoss(dit.forward(x, lx, steps, ctx, lc), target, &dpred);
    dit.backward(dpred);
    nn::clipGradNorm(params, 1.0);
    opt.step();
  };
  step();  // warm-up: first-touch allocations
  const int repeats = options.repeatsOr(11);
  std::vector<double> cpu;
  const auto ms = timeRepeatsCpu(repeats, step, cpu);
  const double flops = 3 * forwardFlops(s, c.freqDim);
  const double gflops = flops / (median(ms) * 1e6);
  return {"nn.train_gflops",
          gflops,
          "GFLOP/s",
          repeats,
          {param("dim", s.dim), param("heads", s.heads), param("blocks", s.blocks),
           param("mlp_hidden", s.mlpHidden), param("batch", s.batch), param("tokens", s.tokens),
           param("context_tokens", s.contextTokens),
           param("params", static_cast<long long>(nn::countParams(params))),
           param("step_ms", median(ms)), param("cpu_gflops", flops / (median(cpu) * 1e6)),
           param("threads", 1)}};
}

// One fast-system inference call: the context's keys/values once, then K denoising passes over
// [state, 4 history, action] tokens, re-encoding the action token before each pass.
std::vector<BenchResult> benchInfer(const BenchOptions& options) {
  const int dim = 256, heads = 4, blocks = 6, hidden = 1024, contextTokens = 96, K = 4;
  const int actionDim = 4, history = 4, tokens = 1 + history + 1;
  nn::DiT<float>::Config c;
  c.dim = dim;
  c.heads = heads;
  c.blocks = blocks;
  c.mlpHidden = hidden;
  c.contextDim = dim;
  c.outDim = actionDim;
  nn::DiT<float> dit(c);
  nn::Rng rng(2);
  dit.init(rng, false);
  nn::Linear<float> actionIn(actionDim, dim);
  actionIn.init(rng);
  const std::vector<float> steps = {75, 50, 25, 0};
  nn::DiTInference infer(dit, steps);
  const nn::Mat<float> context = nn::Mat<float>::Random(dim, contextTokens);
  nn::Mat<float> x = nn::Mat<float>::Random(dim, tokens);  // state and history tokens fixed
  nn::Mat<float> action = nn::Mat<float>::Random(actionDim, 1), predicted(actionDim, 1);
  auto denoiseWith = [&](nn::DiTInference& engine) {
    for (int k = 0; k < K; ++k) {
      actionIn.apply(action, x.rightCols(1));
      engine.run(k, x, tokens - 1, predicted);
      action = 0.5f * action + 0.5f * predicted;  // the schedule's mix; its cost is nothing
    }
  };
  auto denoise = [&] { denoiseWith(infer); };
  infer.setContext(context);
  denoise();
  const int repeats = options.repeatsOr(options.quick ? 3 : 201);
  std::vector<double> fullCpu, cachedCpu;
  const auto full = timeRepeatsCpu(
      repeats,
      [&] {
        infer.setContext(context);
        denoise();
      },
      fullCpu);
  const auto cached = timeRepeatsCpu(repeats, denoise, cachedCpu);
  const std::vector<BenchParam> params = {param("dim", dim),
                                          param("heads", heads),
                                          param("blocks", blocks),
                                          param("mlp_hidden", hidden),
                                          param("attention", "cross,self alternating"),
                                          param("tokens", "1 state + 1 action + 4 history"),
                                          param("context_tokens", contextTokens),
                                          param("K", K),
                                          param("threads", 1),
                                          param("precision", "float32")};
  // The same call with bfloat16 weight products, and its error against the float outputs.
  nn::DiTInference::Config bc;
  bc.bf16 = true;
  nn::DiTInference inferBf16(dit, steps, bc);
  inferBf16.setContext(context);
  double maxErr = 0, maxRef = 0;
  for (int k = 0; k < K; ++k) {
    actionIn.apply(action, x.rightCols(1));
    nn::Mat<float> ref(actionDim, 1), low(actionDim, 1);
    infer.run(k, x, tokens - 1, ref);
    inferBf16.run(k, x, tokens - 1, low);
    maxErr = std::max(maxErr, double((ref - low).cwiseAbs().maxCoeff()));
    maxRef = std::max(maxRef, double(ref.cwiseAbs().maxCoeff()));
  }
  std::vector<double> bf16Cpu;
  const auto bf16Full = timeRepeatsCpu(
      repeats,
      [&] {
        inferBf16.setContext(context);
        denoiseWith(inferBf16);
      },
      bf16Cpu);

  std::vector<BenchResult> out;
  std::vector<BenchParam> fullParams = params;
  fullParams.push_back(param("cpu_ms", median(fullCpu)));
  out.push_back({"nn.dit_infer_ms", median(full), "ms", repeats, fullParams});
  std::vector<BenchParam> cachedParams = params;
  cachedParams.push_back(param("context", "keys/values cached from the previous call"));
  cachedParams.push_back(param("cpu_ms", median(cachedCpu)));
  out.push_back({"nn.dit_infer_cached_ms", median(cached), "ms", repeats, cachedParams});
  std::vector<BenchParam> bf16Params = params;
  bf16Params.back() = param("precision", "bfloat16 weight products, float accumulation");
  bf16Params.push_back(param("cpu_ms", median(bf16Cpu)));
  bf16Params.push_back(param("max_rel_err_vs_f32", maxRef > 0 ? maxErr / maxRef : 0.0));
  bf16Params.push_back(
      param("supported", nn::bf16Supported() ? "avx512_bf16" : "portable fallback"));
  out.push_back({"nn.dit_infer_bf16_ms", median(bf16Full), "ms", repeats, bf16Params});
  return out;
}

std::vector<BenchResult> benchNn(const BenchOptions& options) {
  Eigen::setNbThreads(1);
  std::vector<BenchResult> results;
  results.push_back(benchTrain(options));
  for (auto& r : benchInfer(options)) results.push_back(std::move(r));
  return results;
}

}  // namespace

FSDVLN_BENCH_SUITE(40, "nn",
                   "Neural core on one core: DiT training GFLOP/s, fast-system inference ms",
                   benchNn);

}  // namespace fsd::bench
