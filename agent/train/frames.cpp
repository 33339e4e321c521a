#include "agent/train/frames.h"

#include <atomic>
#include <chrono>
#include <exception>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <thread>

#include "render/gl_context.h"
#include "render/scene_renderer.h"

namespace fsd::agent::train {

FrameStore FrameStore::render(const TrainData& data, const std::vector<int>& episodes,
                              const worlds::CameraConfig& cameraConfig, int threads,
                              const std::function<void(long long, long long)>& progress) {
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

  std::atomic<std::size_t> next{0};
  std::atomic<long long> done{0};
  std::mutex failMutex;
  std::exception_ptr failure;
  std::atomic<bool> failed{false};
  auto work = [&] {
    try {
      auto context = render::GlContext::create();
      std::vector<std::unique_ptr<render::SceneRenderer>> renderers(data.worlds.size());
      cv::Mat rgb;
      for (std::size_t i; !failed && (i = next++) < episodes.size();) {
        const int e = episodes[i];
        const EpisodeSamples& ep = data.episodes[std::size_t(e)];
        auto& r = renderers[std::size_t(ep.world)];
        if (!r) r = std::make_unique<render::SceneRenderer>(data.worlds[std::size_t(ep.world)]);
        std::uint8_t* out = s.pixels_.data() + s.offset_[std::size_t(e)];
        for (int t = 0; t < ep.length(); ++t) {
          r->render(camera, ep.poses[std::size_t(t)], rgb);
          // Rows may be padded: copy row by row into the dense store.
          for (int y = 0; y < s.size_; ++y)
            std::copy_n(rgb.ptr<std::uint8_t>(y), 3 * s.size_,
                        out + (std::size_t(t) * std::size_t(s.size_) + std::size_t(y)) * 3 *
                                  std::size_t(s.size_));
        }
        done += ep.length();
      }
      // GL objects go before the context that made them.
      renderers.clear();
    } catch (...) {
      std::lock_guard<std::mutex> lock(failMutex);
      if (!failure) failure = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < std::max(1, threads); ++i) pool.emplace_back(work);
  while (progress && done < s.frames_ && !failed) {
    progress(done, s.frames_);
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  if (progress) progress(s.frames_, s.frames_);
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
