// The run dump (DESIGN.md): one folder per run with frames/NNNN.png (frame N at step N),
// depth/NNNN.png (ray-cast depth, colour-mapped) and depth_mm/NNNN.png (16-bit millimetres),
// trajectory.json, timing.jsonl when the policy's decisions were timed (measured, so kept out
// of trajectory.json), topdown.png, montage.png, metrics.json when there is a goal, video.mp4 on
// request. It is built in a staging folder (core/staging.h) and moved into place at the end, so
// an error or an interruption leaves no half-written dump.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/runtime/episode_runner.h"
#include "core/staging.h"
#include "sim/episode.h"
#include "sim/metrics.h"
#include "worlds/world.h"

namespace fsd::agent {

inline constexpr const char* kTrajectorySchema = "fsdvln.trajectory/1";
// What --force may replace: a folder whose trajectory.json has kTrajectorySchema and that holds
// nothing else than what a run dump writes.
const FolderKind& runDumpKind();

// What a dump holds besides its trajectory, pictures and metrics; a scenario's `dump` sets it.
struct DumpSettings {
  bool frames = true;
  bool depth = true;
  bool video = false;
};

struct RecorderConfig {
  DumpSettings dump;
  bool topdown = true;
  bool montage = true;
  double depth_max_range_m = 100;  // the camera's: where the depth colour map turns black
  double video_fps = 4;            // a frame is a waypoint, not a time slice
  sim::MetricConvention convention = sim::MetricConvention::Textbook;
  bool force = false;  // replace an earlier run dump (the --force rule of core/staging.h)
};

// What finish() wrote.
struct RunDump {
  std::vector<std::string> files;              // relative to the dump; folders end in '/'
  std::optional<sim::EpisodeMetrics> metrics;  // those of metrics.json; none without a goal
};

class RunRecorder {
 public:
  // Applies the --force rule to `out_dir` (fsd::Error before any work when it refuses).
  RunRecorder(std::string out_dir, RecorderConfig config);
  ~RunRecorder();  // the staging folder of a dump that was not finished goes
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  // What the runner must provide for this dump.
  RunNeeds needs() const;
  // Writes the step's images; keeps what the montage and video need.
  void onStep(const StepView& view);
  // Writes the rest, computes the metrics and moves the dump into place.
  RunDump finish(const RunResult& result, const sim::ResolvedEpisode& episode,
                 const worlds::World& world);

  const std::string& outDir() const { return folder_.path(); }

 private:
  struct Kept;
  RecorderConfig config_;
  StagingFolder folder_;
  std::unique_ptr<Kept> kept_;
};

}  // namespace fsd::agent
