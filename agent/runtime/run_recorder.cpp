#include "agent/runtime/run_recorder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "agent/runtime/run_pictures.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"
#include "render/image_io.h"
#include "sim/metrics_json.h"
#include "sim/occupancy.h"
#include "sim/step_record_json.h"

namespace fsd::agent {
namespace fs = std::filesystem;

struct RunRecorder::Kept {
  std::vector<cv::Mat> frames;  // by step, for the montage and the video
};

namespace {

std::string numbered(const std::string& folder, int step) {
  char name[32];
  std::snprintf(name, sizeof name, "%04d.png", step);
  return folder + "/" + name;
}

// `fsdvln.trajectory/1`: episode id (null when there is none), world, instruction, steps[].
json::Json trajectoryToJson(const sim::Episode& episode,
                            const std::vector<sim::StepRecord>& steps) {
  json::Json doc;
  doc["schema"] = kTrajectorySchema;
  doc["episode_id"] =
      episode.episode_id.empty() ? json::Json(nullptr) : json::Json(episode.episode_id);
  doc["world"] = episode.world;
  doc["instruction"] = episode.instruction;
  json::Json list = json::Json::array();
  for (const sim::StepRecord& r : steps) list.push_back(sim::stepRecordToJson(r));
  doc["steps"] = list;
  return doc;
}

}  // namespace

namespace {

// timing.jsonl: the runtime's measured times, or else the records' measured decision_ms, which
// then leave the records (unless they belong there).
std::string timingLines(const RunResult& result, std::vector<sim::StepRecord>& steps) {
  std::string out;
  const auto ms = [](const std::optional<double>& v) {
    return v ? json::Json(sim::roundForFile(*v, 1e-3)) : json::Json(nullptr);
  };
  if (!result.timing.empty()) {
    for (const StepTiming& t : result.timing) {
      json::Json line;
      line["step"] = t.step;
      line["decision_ms"] = ms(t.decision_ms);
      line["slow_ms"] = ms(t.slow_ms);
      line["fast_ms"] = ms(t.fast_ms);
      out += line.dump() + "\n";
    }
  }
  if (result.decisions_in_records) return out;
  for (sim::StepRecord& r : steps) {
    if (!r.decision_ms) continue;
    if (result.timing.empty()) {
      json::Json line;
      line["step"] = r.step;
      line["decision_ms"] = ms(r.decision_ms);
      out += line.dump() + "\n";
    }
    r.decision_ms.reset();
  }
  return out;
}

std::string eventLines(const std::vector<RunEvent>& events) {
  std::string out;
  for (const RunEvent& e : events) {
    json::Json line;
    line["t_ms"] = sim::roundForFile(e.t_ms, 1e-3);
    line["thread"] = e.thread;
    line["event"] = e.event;
    line["step"] = e.step;
    line["version"] = e.version == 0 ? json::Json(nullptr) : json::Json(e.version);
    out += line.dump() + "\n";
  }
  return out;
}

}  // namespace

const FolderKind& runDumpKind() {
  // timing.jsonl: the measured wall times of the deterministic dual-system modes (DESIGN.md).
  static const FolderKind kind{
      "a run dump",
      "trajectory.json",
      kTrajectorySchema,
      {"frames/*.png", "depth/*.png", "depth_mm/*.png", "metrics.json", "topdown.png",
       "montage.png", "video.mp4", "timing.jsonl", "events.jsonl"}};
  return kind;
}

RunRecorder::RunRecorder(std::string out_dir, RecorderConfig config)
    : config_(config),
      folder_(std::move(out_dir), runDumpKind(), config.force),
      kept_(std::make_unique<Kept>()) {
  const fs::path staging = folder_.staging();
  if (config_.dump.frames) fs::create_directory(staging / "frames");
  if (config_.dump.depth) {
    fs::create_directory(staging / "depth");
    fs::create_directory(staging / "depth_mm");
  }
}

RunRecorder::~RunRecorder() = default;

RunNeeds RunRecorder::needs() const {
  RunNeeds n;
  n.frames = config_.dump.frames || config_.dump.video || config_.montage;
  n.depth = config_.dump.depth;
  return n;
}

void RunRecorder::onStep(const StepView& view) {
  const int step = view.record.step;
  if (view.frame) {
    if (config_.dump.frames) {
      render::writePng(numbered(folder_.staging() + "/frames", step), *view.frame);
    }
    if (kept_->frames.size() <= static_cast<std::size_t>(step)) kept_->frames.resize(step + 1);
    kept_->frames[step] = view.frame->clone();
  }
  if (view.depth && config_.dump.depth) {
    const sim::DepthImage& d = *view.depth;
    const cv::Mat m(d.height, d.width, CV_32F, const_cast<float*>(d.depth.data()));
    render::writePng(numbered(folder_.staging() + "/depth", step),
                     render::colorizeDepth(m, config_.depth_max_range_m));
    render::writePng(numbered(folder_.staging() + "/depth_mm", step),
                     render::depthToMillimetres(m));
  }
}

RunDump RunRecorder::finish(const RunResult& result, const sim::ResolvedEpisode& episode,
                            const worlds::World& world) {
  const std::string& dir = folder_.staging();
  RunDump dump;
  std::vector<std::string>& files = dump.files;
  const auto put = [&](const std::string& rel, const std::string& text) {
    writeFileAtomic(dir + "/" + rel, text);
    files.push_back(rel);
  };
  if (config_.dump.frames) files.push_back("frames/");
  if (config_.dump.depth) {
    files.push_back("depth/");
    files.push_back("depth_mm/");
  }
  // Measured wall times never go into a file that promises the same bytes (DESIGN.md): the
  // decision times leave trajectory.json for timing.jsonl, so that two runs with one seed give
  // the same dump apart from timing.jsonl.
  std::vector<sim::StepRecord> steps = result.steps;
  const std::string timing = timingLines(result, steps);
  put("trajectory.json", json::dumpReadable(trajectoryToJson(episode.episode, steps)));
  if (!timing.empty()) put("timing.jsonl", timing);
  if (!result.events.empty()) put("events.jsonl", eventLines(result.events));
  if (const auto input = sim::metricsInput(episode)) {
    dump.metrics = sim::computeMetrics(result.steps, *input, config_.convention);
    put("metrics.json", json::dumpReadable(sim::metricsToJson(*dump.metrics)));
  }
  if (config_.topdown) {
    render::writePng(dir + "/topdown.png", drawRunTopdown(world, episode, result.steps));
    files.push_back("topdown.png");
  }
  if (config_.montage && !kept_->frames.empty()) {
    render::writePng(dir + "/montage.png",
                     drawRunMontage(episode.episode, result.steps, kept_->frames));
    files.push_back("montage.png");
  }
  if (config_.dump.video && !kept_->frames.empty()) {
    const std::string path = dir + "/video.mp4";
    const cv::Size size = kept_->frames.front().size();
    cv::VideoWriter writer(path, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), config_.video_fps,
                           size);
    if (!writer.isOpened()) {
      throw Error(folder_.path() + "/video.mp4: cannot write: OpenCV has no MPEG-4 encoder here");
    }
    // A dual-system run (its records carry hover_s) is timed on the simulated clock: waypoint
    // N's frame stays up from its arrival until the UAV reaches N + 1 (its hover included), so
    // the video shows the flight at a real UAV's pace; other runs show one frame per waypoint.
    const bool realPace = result.steps.size() > 1 && result.steps[1].hover_s.has_value();
    cv::Mat bgr;
    double shown = 0;  // simulated seconds covered by the frames written so far
    for (std::size_t i = 0; i < kept_->frames.size(); ++i) {
      cv::cvtColor(kept_->frames[i], bgr, cv::COLOR_RGB2BGR);
      int repeats = 1;
      if (realPace) {
        const double until = i + 1 < result.steps.size() ? result.steps[i + 1].sim_time_s
                                                         : result.steps[i].sim_time_s + 1;
        repeats = std::max(1, int(std::lround((until - shown) * config_.video_fps)));
        shown += repeats / config_.video_fps;
      }
      for (int r = 0; r < repeats; ++r) writer.write(bgr);
    }
    writer.release();
    files.push_back("video.mp4");
  }

  folder_.commit();
  return dump;
}

}  // namespace fsd::agent
