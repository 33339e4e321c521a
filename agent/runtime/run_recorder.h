// The run dump (DESIGN.md): one folder per run with frames/NNNN.png (frame N at step N),
// depth/NNNN.png (ray-cast depth, colour-mapped) and depth_mm/NNNN.png (16-bit millimetres),
// trajectory.json, topdown.png, montage.png, metrics.json when there is a goal, video.mp4 on
// request. Everything is written into a hidden temporary folder beside the target and renamed
// at the end, so an error or an interruption leaves no half-written dump.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/runtime/episode_runner.h"
#include "sim/metrics.h"
#include "worlds/world.h"

namespace fsd::agent {

struct RecorderConfig {
  bool frames = true;
  bool depth = true;
  bool video = false;
  bool topdown = true;
  bool montage = true;
  double depth_max_range = 100;  // the camera's: where the depth colour map turns black
  double video_fps = 4;  // a frame is a waypoint, not a time slice
  sim::MetricConvention metrics = sim::MetricConvention::Textbook;
  bool force = false;  // replace an existing folder
};

// What the dump says about the run besides its steps.
struct RunInfo {
  std::string episode_id;
  std::string world;  // the world file as the user named it, or "generated:STYLE:SEED"
  std::string instruction;
  std::optional<sim::Goal> goal;
  std::vector<worlds::Vec3> reference_path;
  std::vector<sim::Clause> clauses;
};

class RunRecorder {
 public:
  // Refuses (fsd::Error) an existing non-empty `out_dir` unless config.force, before any work.
  RunRecorder(std::string out_dir, RecorderConfig config);
  ~RunRecorder();  // removes the temporary folder of a dump that was not finished
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  // What the runner must provide for this dump.
  RunNeeds needs() const;
  // Writes the step's images; keeps what the montage and video need.
  void onStep(const StepView& view);
  // Writes the rest and moves the dump into place. Returns the files written, relative.
  std::vector<std::string> finish(const RunResult& result, const RunInfo& info,
                                  const worlds::World& world);

  const std::string& outDir() const { return out_dir_; }

 private:
  struct Kept;
  std::string out_dir_;     // as the user named it, for messages
  std::string target_dir_;  // absolute, where the dump goes
  std::string tmp_dir_;
  RecorderConfig config_;
  std::unique_ptr<Kept> kept_;
  bool finished_ = false;
};

// `fsdvln.trajectory/1` text: episode id, world, instruction, steps[] of step records.
std::string trajectoryJson(const RunInfo& info, const std::vector<sim::StepRecord>& steps);

}  // namespace fsd::agent
