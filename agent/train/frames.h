// The frames of training samples, rendered once by worker threads (each with its own GL
// context and a renderer per world) and kept in memory as bytes: at the default 96 x 96 a frame
// is 27 KB, every waypoint of the 24,000 train episodes 15 GB, so a run renders the episodes it
// trains on (TrainConfig::episodes).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "agent/slow/slow_system.h"
#include "agent/train/samples.h"

namespace fsd::agent::train {

// The frames live in memory: refuse a run that cannot hold the frames of `episodes` at size x
// size (more than 80 % of the machine's memory) rather than be killed by the kernel an hour in.
void checkFramesFit(const TrainData& data, const std::vector<int>& episodes, int size);

class FrameStore {
 public:
  // Renders every waypoint of `episodes` (indices into data.episodes) through `camera` (the
  // policy's camera: the model's input size) on `threads` threads; progress(done, total) is
  // called from the calling thread. The bytes do not depend on the thread count.
  // `acrossRanks` (a collective under mpirun -n R): each rank renders the episodes i % R == r
  // of the list and receives the others' (progress counts this rank's share).
  static FrameStore render(const TrainData& data, const std::vector<int>& episodes,
                           const worlds::CameraConfig& camera, int threads,
                           const std::function<void(long long, long long)>& progress = {},
                           bool acrossRanks = false);

  bool has(int episode) const;
  // Waypoint t of an episode as a frame view (RGB rows, the layout the policy receives).
  slow::RgbView frame(int episode, int t) const;
  std::size_t bytes() const { return pixels_.size(); }
  long long frames() const { return frames_; }
  int size() const { return size_; }

 private:
  int size_ = 0;
  long long frames_ = 0;
  std::vector<long long> offset_;  // per data episode: first frame's byte offset, -1 = absent
  std::vector<std::uint8_t> pixels_;
};

}  // namespace fsd::agent::train
