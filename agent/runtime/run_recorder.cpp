#include "agent/runtime/run_recorder.h"

#include <cstdio>
#include <filesystem>
#include <system_error>

#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "agent/runtime/run_pictures.h"
#include "render/image_io.h"
#include "sim/occupancy.h"
#include "core/error.h"
#include "core/files.h"
#include "core/json_reader.h"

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

}  // namespace

RunRecorder::RunRecorder(std::string out_dir, RecorderConfig config)
    : out_dir_(std::move(out_dir)), config_(config), kept_(std::make_unique<Kept>()) {
  if (out_dir_.empty()) throw Error("--out: expected a folder for the run dump, got ''");
  std::error_code ec;
  // Absolute and normal, so that "." or "runs/" still name a folder with a parent and a name.
  fs::path target = fs::absolute(out_dir_).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();  // "runs/" -> "runs"
  target_dir_ = target.string();
  if (fs::exists(target, ec)) {
    if (!fs::is_directory(target, ec)) {
      throw Error(out_dir_ + ": expected a folder for the run dump, got a file");
    }
    if (!fs::is_empty(target, ec) && !config_.force) {
      throw Error(out_dir_ + ": expected a new or empty folder, got one with files in it "
                             "(use --force to replace it)");
    }
    // --force replaces a run dump, never some other folder that a typo named.
    if (!fs::is_empty(target, ec) && !fs::exists(target / "trajectory.json", ec)) {
      throw Error(out_dir_ + ": expected a run dump (with trajectory.json) to replace, got a "
                             "folder that is not one");
    }
  }
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    throw Error(out_dir_ + ": cannot write: folder " + parent.string() + " does not exist");
  }
  const std::string name = target.filename().empty() ? std::string("run") : target.filename().string();
  tmp_dir_ = (parent / ("." + name + ".partial-" + std::to_string(getpid()))).string();
  fs::remove_all(tmp_dir_, ec);
  if (!fs::create_directory(tmp_dir_, ec)) {
    throw Error(out_dir_ + ": cannot write: " + ec.message());
  }
  if (config_.frames) fs::create_directory(fs::path(tmp_dir_) / "frames");
  if (config_.depth) {
    fs::create_directory(fs::path(tmp_dir_) / "depth");
    fs::create_directory(fs::path(tmp_dir_) / "depth_mm");
  }
}

RunRecorder::~RunRecorder() {
  if (!finished_ && !tmp_dir_.empty()) {
    std::error_code ec;
    fs::remove_all(tmp_dir_, ec);
  }
}

RunNeeds RunRecorder::needs() const {
  RunNeeds n;
  n.frames = config_.frames || config_.video || config_.montage;
  n.depth = config_.depth;
  return n;
}

void RunRecorder::onStep(const StepView& view) {
  const int step = view.record.step;
  if (view.frame) {
    if (config_.frames) render::writePng(numbered(tmp_dir_ + "/frames", step), *view.frame);
    if (kept_->frames.size() <= static_cast<std::size_t>(step)) kept_->frames.resize(step + 1);
    kept_->frames[step] = view.frame->clone();
  }
  if (view.depth && config_.depth) {
    const sim::DepthImage& d = *view.depth;
    const cv::Mat m(d.height, d.width, CV_32F, const_cast<float*>(d.depth.data()));
    render::writePng(numbered(tmp_dir_ + "/depth", step),
                     render::colorizeDepth(m, config_.depth_max_range));
    render::writePng(numbered(tmp_dir_ + "/depth_mm", step), render::depthToMillimetres(m));
  }
}

std::string trajectoryJson(const RunInfo& info, const std::vector<sim::StepRecord>& steps) {
  json::Json doc;
  doc["schema"] = "fsdvln.trajectory/1";
  doc["episode_id"] = info.episode_id.empty() ? json::Json(nullptr) : json::Json(info.episode_id);
  doc["world"] = info.world;
  doc["instruction"] = info.instruction;
  json::Json list = json::Json::array();
  for (const sim::StepRecord& r : steps) list.push_back(json::Json::parse(sim::stepRecordJson(r)));
  doc["steps"] = list;
  return json::dumpReadable(doc);
}

std::vector<std::string> RunRecorder::finish(const RunResult& result, const RunInfo& info,
                                             const worlds::World& world) {
  std::vector<std::string> files;
  const auto put = [&](const std::string& rel, const std::string& text) {
    writeFileAtomic(tmp_dir_ + "/" + rel, text);
    files.push_back(rel);
  };
  if (config_.frames) files.push_back("frames/");
  if (config_.depth) {
    files.push_back("depth/");
    files.push_back("depth_mm/");
  }
  put("trajectory.json", trajectoryJson(info, result.steps));
  if (info.goal) {
    sim::MetricsInput mi;
    mi.goal = *info.goal;
    mi.reference_path = info.reference_path;
    put("metrics.json", sim::metricsFileText(sim::computeMetrics(result.steps, mi, config_.metrics)));
  }
  if (config_.topdown) {
    render::writePng(tmp_dir_ + "/topdown.png", drawRunTopdown(world, info, result.steps));
    files.push_back("topdown.png");
  }
  if (config_.montage && !kept_->frames.empty()) {
    render::writePng(tmp_dir_ + "/montage.png", drawRunMontage(info, result.steps, kept_->frames));
    files.push_back("montage.png");
  }
  if (config_.video && !kept_->frames.empty()) {
    const std::string path = tmp_dir_ + "/video.mp4";
    const cv::Size size = kept_->frames.front().size();
    cv::VideoWriter writer(path, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), config_.video_fps,
                           size);
    if (!writer.isOpened()) {
      throw Error(out_dir_ + "/video.mp4: cannot write: OpenCV has no MPEG-4 encoder here");
    }
    cv::Mat bgr;
    for (const cv::Mat& f : kept_->frames) {
      cv::cvtColor(f, bgr, cv::COLOR_RGB2BGR);
      writer.write(bgr);
    }
    writer.release();
    files.push_back("video.mp4");
  }

  std::error_code ec;
  if (fs::exists(target_dir_, ec)) fs::remove_all(target_dir_, ec);
  fs::rename(tmp_dir_, target_dir_, ec);
  if (ec) throw Error(out_dir_ + ": cannot write: " + ec.message());
  finished_ = true;
  return files;
}

}  // namespace fsd::agent
