#include "agent/train/frames.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <memory>
#include <opencv2/core.hpp>

#include "agent/train/train_loop.h"
#include "core/cluster.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/text.h"
#include "render/gl_context.h"
#include "render/scene_renderer.h"

namespace fsd::agent::train {

namespace {

// The ranks of this job on this machine, each holding every frame (OpenMPI's launcher says how
// many; 1 when not distributed or not told).
int ranksHere() {
  if (!cluster::distributed()) return 1;
  const char* v = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  const int n = v ? std::atoi(v) : 1;
  return std::max(1, n);
}

}  // namespace

void checkFramesFit(const TrainData& data, const std::vector<int>& episodes, int size) {
  long long waypoints = 0;
  for (int e : episodes) waypoints += data.episodes[std::size_t(e)].length();
  const int ranks = ranksHere();
  const double need = double(waypoints) * 3.0 * size * size * ranks;
  const double have = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
  if (have > 0 && need > 0.8 * have)
    throw Error(
        "train config: /episodes: the frames of " + std::to_string(waypoints) + " waypoints at " +
        std::to_string(size) + " x " + std::to_string(size) + " need " + fixed(need / 1e9, 1) +
        " GB" +
        (ranks > 1 ? " (" + std::to_string(ranks) + " ranks on this machine, a copy each)" : "") +
        ", more than 80 % of this machine's " + fixed(have / 1e9, 1) +
        " GB; train on fewer episodes");
}

FrameStore FrameStore::render(const TrainData& data, const std::vector<int>& episodes,
                              const worlds::CameraConfig& cameraConfig, int threads,
                              const std::function<void(long long, long long)>& progress,
                              bool acrossRanks) {
  FrameStore s;
  s.size_ = cameraConfig.width;
  const std::size_t frameBytes = std::size_t(3) * std::size_t(s.size_) * std::size_t(s.size_);
  s.offset_.assign(data.episodes.size(), -1);
  for (int e : episodes) {
    s.offset_[std::size_t(e)] = s.frames_ * (long long)frameBytes;
    s.frames_ += data.episodes[std::size_t(e)].length();
  }
  s.pixels_.assign(std::size_t(s.frames_) * frameBytes, 0);
  const worlds::Camera camera(cameraConfig);

  // Per worker: its GL context and a renderer per world, made on first use on that thread and
  // released there (worker_done), renderers before the context that made them.
  struct WorkerGl {
    std::unique_ptr<render::GlContext> context;
    std::vector<std::unique_ptr<render::SceneRenderer>> renderers;
    cv::Mat rgb;
  };
  std::vector<WorkerGl> gl(std::size_t(std::max(1, threads)));
  // The indices of `episodes` this process renders.
  const bool shared = acrossRanks && cluster::distributed();
  const std::vector<long long> share =
      cluster::shareOf(static_cast<long long>(episodes.size()), shared ? cluster::rank() : 0,
                       shared ? cluster::size() : 1);
  long long shareFrames = 0;
  for (long long i : share)
    shareFrames += data.episodes[std::size_t(episodes[std::size_t(i)])].length();
  std::atomic<long long> done{0};
  ParallelOptions po;
  po.threads = threads;
  if (progress) po.progress = [&](long long, long long) { progress(done, shareFrames); };
  po.worker_done = [&](int w) {
    gl[std::size_t(w)].renderers.clear();
    gl[std::size_t(w)].context.reset();
  };
  parallelEpisodes(static_cast<long long>(share.size()), po, [&](int w, long long j) {
    const long long i = share[std::size_t(j)];
    WorkerGl& g = gl[std::size_t(w)];
    if (!g.context) {
      g.context = render::GlContext::create();
      g.renderers.resize(data.worlds.size());
    }
    const int e = episodes[std::size_t(i)];
    const EpisodeSamples& ep = data.episodes[std::size_t(e)];
    auto& r = g.renderers[std::size_t(ep.world)];
    if (!r) r = std::make_unique<render::SceneRenderer>(data.worlds[std::size_t(ep.world)]);
    std::uint8_t* out = s.pixels_.data() + s.offset_[std::size_t(e)];
    for (int t = 0; t < ep.length(); ++t) {
      r->render(camera, ep.poses[std::size_t(t)], g.rgb);
      // Rows may be padded: copy row by row into the dense store.
      for (int y = 0; y < s.size_; ++y)
        std::copy_n(g.rgb.ptr<std::uint8_t>(y), 3 * s.size_,
                    out + (std::size_t(t) * std::size_t(s.size_) + std::size_t(y)) * 3 *
                              std::size_t(s.size_));
    }
    done += ep.length();
  });
  if (shared) {
    shareItems(
        static_cast<long long>(episodes.size()),
        [&](long long i) {
          return frameBytes *
                 std::size_t(data.episodes[std::size_t(episodes[std::size_t(i)])].length());
        },
        [&](long long i) {
          return reinterpret_cast<char*>(s.pixels_.data() +
                                         s.offset_[std::size_t(episodes[std::size_t(i)])]);
        });
  }
  if (progress) progress(shareFrames, shareFrames);
  return s;
}

bool FrameStore::has(int episode) const {
  return episode >= 0 && std::size_t(episode) < offset_.size() &&
         offset_[std::size_t(episode)] >= 0;
}

slow::RgbView FrameStore::frame(int episode, int t) const {
  const std::size_t frameBytes = std::size_t(3) * std::size_t(size_) * std::size_t(size_);
  return {pixels_.data() + offset_[std::size_t(episode)] + std::size_t(t) * frameBytes, size_,
          size_, 3L * size_};
}

}  // namespace fsd::agent::train
