// fsdvln._core.Simulation: the simulator and renderer of one Env (python/fsdvln/env.py builds
// the Gymnasium API on it). Every call releases the GIL; with frames, calls run on the Env's
// own worker thread (worker.h). Images are written straight into NumPy arrays the caller
// allocated, so an observation owns its pixels.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "agent/fast/state.h"
#include "agent/runtime/environment.h"
#include "agent/runtime/run_recorder.h"
#include "core/error.h"
#include "core/json_reader.h"
#include "python/src/bindings.h"
#include "python/src/worker.h"
#include "sim/episode.h"
#include "sim/metrics.h"
#include "sim/metrics_json.h"
#include "sim/step_record.h"
#include "worlds/world_json.h"

namespace py = pybind11;

namespace fsd::python {
namespace {

using json::Json;
using json::ObjectReader;

// Keyword arguments are not files: a key that is not read is a misspelling, refused.
void onlyKeys(const std::string& label, const Json& v, const std::string& ptr,
              const std::vector<std::string>& keys) {
  std::string words;
  for (const std::string& k : keys) words += (words.empty() ? "" : ", ") + k;
  for (const auto& item : v.items())
    if (std::find(keys.begin(), keys.end(), item.key()) == keys.end())
      throw Error(label + ": " + json::childPointer(ptr, item.key()) + ": expected one of " +
                  words + ", got an unknown key");
}

// Positions within the reach of every world (worlds::kMaxWorldCoordinate): far beyond it,
// distances overflow into inf and NaN rewards.
worlds::Vec3 readPosition(ObjectReader& r, const std::string& key) {
  const auto pos = r.numbers(key, 3);
  for (double x : pos)
    if (std::abs(x) > 10 * worlds::kMaxWorldCoordinate)
      r.failAt(key, "coordinates within " + std::to_string(int(10 * worlds::kMaxWorldCoordinate)) +
                        " m of the origin");
  return {pos[0], pos[1], pos[2]};
}

sim::FilePose readPose(const std::string& label, const Json& v, const std::string& ptr) {
  ObjectReader r(label, v, ptr);
  onlyKeys(label, v, ptr, {"position", "yaw_deg"});
  sim::FilePose p;
  p.position = readPosition(r, "position");
  p.yaw_deg = worlds::wrapDeg(r.optionalNumber("yaw_deg").value_or(0.0));
  return p;
}

// What env.py hands over as JSON: every keyword of Env, checked here with the file readers'
// messages ("Env: /camera/width: expected ..."), so that Python and files say the same.
struct Options {
  int index = 0;
  agent::EnvironmentConfig environment;
  bool frames = true, depth = false;
  bool render_thread = true;
  sim::MetricConvention convention = sim::MetricConvention::Textbook;
  sim::EpisodeOverrides overrides;
};

Options readOptions(const std::string& text) {
  const std::string label = "Env";
  const Json doc = json::parse(text, label);
  ObjectReader r(label, doc, "");
  Options o;
  o.index = static_cast<int>(r.optionalInteger("index", 0, 1LL << 30).value_or(0));
  if (const Json* c = r.get("camera"); c && !c->is_null()) {
    ObjectReader cr(label, *c, "/camera");
    onlyKeys(label, *c, "/camera", {"width", "height", "fov_deg", "pitch_deg", "max_range"});
    worlds::CameraConfig& cam = o.environment.camera;
    cam.width = static_cast<int>(cr.optionalInteger("width", 8, 4096).value_or(cam.width));
    cam.height = static_cast<int>(cr.optionalInteger("height", 8, 4096).value_or(cam.height));
    if (const auto f = cr.optionalNumber("fov_deg")) {
      if (*f <= 0 || *f >= 180) cr.failAt("fov_deg", "a field of view in (0, 180) degrees");
      cam.fov_deg = *f;
    }
    if (const auto p = cr.optionalNumber("pitch_deg")) {
      if (*p < -90 || *p > 90) cr.failAt("pitch_deg", "a pitch in [-90, 90] degrees");
      cam.pitch_deg = *p;
    }
    if (const auto m = cr.optionalNumber("max_range")) {
      if (*m <= 0) cr.failAt("max_range", "a positive range in metres");
      cam.max_range = *m;
    }
  }
  if (const Json* f = r.get("frames")) {
    if (!f->is_boolean()) json::failValue(label, "/frames", "true or false", *f);
    o.frames = f->get<bool>();
  }
  if (const Json* d = r.get("depth")) {
    if (!d->is_boolean()) json::failValue(label, "/depth", "true or false", *d);
    o.depth = d->get<bool>();
  }
  if (const Json* t = r.get("render_thread")) {
    if (!t->is_boolean()) json::failValue(label, "/render_thread", "true or false", *t);
    o.render_thread = t->get<bool>();
  }
  if (const auto m = r.optionalString("metrics")) {
    try {
      o.convention = sim::requireConvention(*m);
    } catch (const Error&) {
      r.failAt("metrics", "one of textbook, aerialvln, openfly, citynav, traveluav");
    }
  }
  if (const Json* s = r.get("start"); s && !s->is_null())
    o.overrides.start = readPose(label, *s, "/start");
  if (const Json* g = r.get("goal"); g && !g->is_null()) {
    ObjectReader gr(label, *g, "/goal");
    onlyKeys(label, *g, "/goal", {"position", "radius_m"});
    sim::Goal goal{readPosition(gr, "position"), sim::kDefaultGoalRadius};
    if (gr.has("radius_m")) goal.radius_m = gr.positive("radius_m");
    o.overrides.goal = goal;
  }
  if (const Json* i = r.get("instruction"); i && !i->is_null()) {
    if (!i->is_string()) json::failValue(label, "/instruction", "a string", *i);
    o.overrides.instruction =
        sim::requireLength(label, "/instruction", i->get<std::string>(), sim::kMaxInstructionChars);
  }
  if (const auto n = r.optionalInteger("max_steps", 1, 100000)) o.overrides.max_steps = int(*n);
  r.finish();
  return o;
}

bool endsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// A float32 [H, W] or uint8 [H, W, 3] array of the camera's size, C-contiguous and writable;
// never a converted copy (the pixels would go into a temporary).
template <typename T>
T* checkedBuffer(const py::object& o, int h, int w, int c, const char* what) {
  const std::string expected = std::string("Simulation: ") + what +
                               ": expected a writable C-contiguous " +
                               (c ? "uint8 array of " : "float32 array of ") + std::to_string(h) +
                               " x " + std::to_string(w) + (c ? " x 3" : "");
  if (!py::isinstance<py::array>(o)) throw Error(expected);
  py::array a = py::reinterpret_borrow<py::array>(o);
  const bool ok = a.dtype().equal(py::dtype::of<T>()) && a.ndim() == (c ? 3 : 2) &&
                  a.shape(0) == h && a.shape(1) == w && (!c || a.shape(2) == c) &&
                  (a.flags() & py::array::c_style) && a.writeable();
  if (!ok) throw Error(expected);
  return static_cast<T*>(a.mutable_data());
}

class Simulation {
 public:
  Simulation(const std::string& path, const std::string& options) : options_(readOptions(options)) {
    if (!std::filesystem::exists(path)) throw Error(path + ": no such file");
    if (endsWith(path, ".jsonl")) {
      episodes_ = sim::loadEpisodes(path);
      if (episodes_.empty()) throw Error(path + ": no episodes in the file");
      if (options_.index >= int(episodes_.size()))
        throw Error("Env: /index: expected an episode index below " +
                    std::to_string(episodes_.size()) + " (" + path + " holds " +
                    std::to_string(episodes_.size()) + "), got " + std::to_string(options_.index));
    } else {
      world_ = worlds::loadWorld(path);
      worldPath_ = path;
      if (!options_.overrides.start)
        throw Error(
            "Env: /start: expected a start pose for a world file (start=(x, y, z, "
            "yaw_deg)), got none");
      options_.overrides.world = path;
      options_.overrides.world_path = path;
    }
    // Refuse a camera the renderer cannot build now, not at the first frame.
    worlds::Camera check(options_.environment.camera);
    if (options_.frames && options_.render_thread) worker_ = std::make_unique<Worker>();
    select(options_.index);
  }

  ~Simulation() {
    // The GL context goes on the thread that made it (with render_thread=False, on whichever
    // thread Python drops the Env: nothing else uses the context by then).
    const auto release = [this] {
      recorder_.reset();
      env_.reset();
    };
    if (worker_)
      worker_->run(release);
    else
      release();
  }

  int episodes() const { return int(episodes_.size()); }
  int index() const { return index_; }
  py::dict camera() const {
    const worlds::CameraConfig& c = options_.environment.camera;
    py::dict d;
    d["width"] = c.width;
    d["height"] = c.height;
    d["fov_deg"] = c.fov_deg;
    d["pitch_deg"] = c.pitch_deg;
    d["max_range"] = c.max_range;
    return d;
  }
  bool frames() const { return options_.frames; }
  bool depth() const { return options_.depth; }
  std::string convention() const { return sim::toString(options_.convention); }

  // Starts episode `index` (-1: the current one again); dump: a run dump folder to record
  // into ("" for none). Returns step 0 as its JSON record.
  std::string reset(int index, const std::string& dump, bool force, py::object rgb,
                    py::object depth) {
    Busy busy(*this);
    if (index >= 0) {
      if (episodes_.empty() && index != 0)
        throw Error(
            "reset: options[\"index\"]: expected 0 for an Env made from a world file, "
            "got " +
            std::to_string(index));
      if (!episodes_.empty() && index >= int(episodes_.size()))
        throw Error("reset: options[\"index\"]: expected an episode index below " +
                    std::to_string(episodes_.size()) + ", got " + std::to_string(index));
    }
    Images images = bufferFor(rgb, depth);
    std::string out;
    {
      py::gil_scoped_release release;
      onWorker([&] {
        // A reset that fails leaves an Env that must be reset again (step says so), never one
        // half on the old episode and half on the new.
        steps_.clear();
        recorder_.reset();
        dumped_.reset();
        try {
          if (!dump.empty()) {
            agent::RecorderConfig rc;
            rc.convention = options_.convention;
            rc.depth_max_range_m = options_.environment.camera.max_range;
            rc.force = force;
            recorder_ = std::make_unique<agent::RunRecorder>(dump, rc);
          }
          if (index >= 0 && index != index_) select(index);
          ensureEnvironment();
          const sim::Episode& e = run_.episode;
          steps_.push_back(env_->sim().reset(e.start, run_.goal(), e.max_steps));
          tracker_.reset(agent::fast::uavPose(e.start.position, e.start.yaw_deg));
          observe(images);
        } catch (const Error& e) {
          steps_.clear();
          recorder_.reset();
          // The command's advice, in Python's words.
          std::string m = e.what();
          const std::string flag = "use --force";
          if (const auto at = m.find(flag); at != std::string::npos)
            m.replace(at, flag.size(), "use options={\"force\": True}");
          throw Error(m);
        } catch (...) {
          steps_.clear();
          recorder_.reset();
          throw;
        }
        out = sim::stepRecordJson(steps_.back());
      });
    }
    return out;
  }

  // The record, and the distance to the goal before and after the move (None without a goal),
  // so that the reward comes from the simulator's state whatever Python was interrupted by.
  py::tuple step(int action, py::object rgb, py::object depth) {
    Busy busy(*this);
    if (action < 0 || action > 7)
      throw Error("step: action: expected an action id 0-7 or a name (" + sim::actionNameList() +
                  "), got " + std::to_string(action));
    if (steps_.empty()) throw Error("step: call reset() first");
    if (steps_.back().done)
      throw Error(std::string("step: the episode has ended (") +
                  sim::toString(steps_.back().reason) + " at step " +
                  std::to_string(steps_.back().step) + "): call reset()");
    Images images = bufferFor(rgb, depth);
    std::string out;
    const std::optional<double> before = distanceToGoal();
    {
      py::gil_scoped_release release;
      onWorker([&] {
        const auto a = static_cast<sim::Action>(action);
        steps_.push_back(env_->sim().step(a));
        const sim::StepRecord& r = steps_.back();
        tracker_.update(a, agent::fast::uavPose(r.position, r.yaw_deg));
        observe(images);
        out = sim::stepRecordJson(r);
      });
    }
    return py::make_tuple(out, before, distanceToGoal());
  }

  // The current waypoint's record (None before the first reset, or after one that failed).
  std::optional<std::string> record() const {
    if (steps_.empty()) return std::nullopt;
    return sim::stepRecordJson(steps_.back());
  }

  std::vector<double> state() const {
    const agent::fast::StateVector s = tracker_.features();
    return {s.begin(), s.end()};
  }
  static std::vector<std::string> stateNames() {
    const auto& n = agent::fast::stateDimNames();
    return {n.begin(), n.end()};
  }
  std::vector<int> actions() const {
    std::vector<int> a;
    for (sim::Action x : tracker_.actions()) a.push_back(int(x));
    return a;
  }

  // The episode as an episode file's line (its world path as the file names it).
  std::string episode() const { return sim::episodeToJson(run_.episode); }
  bool hasGoal() const { return run_.has_goal; }
  std::optional<double> distanceToGoal() const {
    if (!run_.has_goal || steps_.empty()) return std::nullopt;
    const worlds::Vec3 d = steps_.back().position - run_.episode.goal.position;
    return std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  }
  // fsdvln.metrics/1 of the steps so far, as an evaluation's episodes.jsonl states them; None
  // without a goal.
  std::optional<std::string> metrics() const {
    const auto input = sim::metricsInput(run_);
    if (!input || steps_.empty()) return std::nullopt;
    return sim::metricsToJson(sim::computeMetrics(steps_, *input, options_.convention)).dump();
  }
  std::optional<std::string> dumped() const { return dumped_; }

 private:
  struct Images {
    std::uint8_t* rgb = nullptr;
    float* depth = nullptr;
  };
  // One Python thread at a time: a second one gets an error, not a race.
  struct Busy {
    explicit Busy(Simulation& s) : s_(s) {
      if (s_.busy_.exchange(true))
        throw Error(
            "Env: in use by another thread (an Env steps on one thread at a time; make "
            "one Env per thread)");
    }
    ~Busy() { s_.busy_ = false; }
    Simulation& s_;
  };

  void onWorker(const std::function<void()>& task) {
    if (worker_) {
      worker_->run(task);
      return;
    }
    if (options_.frames) {
      // render_thread=False: the GL context is the first caller's, and stays there.
      const std::thread::id me = std::this_thread::get_id();
      if (owner_ == std::thread::id()) owner_ = me;
      if (owner_ != me)
        throw Error(
            "Env: made with render_thread=False, its frames are rendered on the thread "
            "that first used it (a GL context stays on the thread that made it), and "
            "this is another thread: make it with render_thread=True to step it from "
            "any thread");
    }
    task();
  }

  Images bufferFor(py::object rgb, py::object depth) {
    const worlds::CameraConfig& c = options_.environment.camera;
    Images im;
    if (!rgb.is_none()) {
      if (!options_.frames) throw Error("Simulation: rgb: this Env was made with frames=False");
      im.rgb = checkedBuffer<std::uint8_t>(rgb, c.height, c.width, 3, "rgb");
    }
    if (!depth.is_none()) {
      im.depth = checkedBuffer<float>(depth, c.height, c.width, 0, "depth");
    }
    return im;
  }

  void select(int index) {
    if (!episodes_.empty()) {
      const sim::Episode& e = episodes_.at(std::size_t(index));
      if (e.world_path != worldPath_) {
        // Loaded before anything changes, so that a missing world leaves the Env as it was.
        worlds::World world = worlds::loadWorld(e.world_path);
        // Called on the worker (or before any frame): the next reset builds the new world's.
        env_.reset();
        world_ = std::move(world);
        worldPath_ = e.world_path;
      }
      run_ = sim::resolveEpisode(e, options_.overrides);
    } else {
      run_ = sim::resolveEpisode(std::nullopt, options_.overrides);
    }
    index_ = index;
  }

  void ensureEnvironment() {
    if (!env_) env_ = std::make_unique<agent::Environment>(*world_, options_.environment);
  }

  // The images of the current waypoint, into the caller's arrays and the run dump.
  void observe(const Images& images) {
    const bool wantFrame = images.rgb || (recorder_ && recorder_->needs().frames);
    const bool wantDepth = images.depth || (recorder_ && recorder_->needs().depth);
    const worlds::CameraConfig& c = options_.environment.camera;
    const cv::Mat* frame = nullptr;
    cv::Mat into;
    if (images.rgb) {
      // The renderer writes straight into the observation's array (a Mat over its memory).
      into = cv::Mat(c.height, c.width, CV_8UC3, images.rgb);
      env_->frame(env_->camera(), env_->sim().pose(), into);
      if (into.data != images.rgb)
        throw std::logic_error("Simulation: the renderer reallocated the frame");
      frame = &into;
    } else if (wantFrame) {
      frame = &env_->frame();
    }
    sim::DepthImage depth;
    if (wantDepth) depth = env_->depth();
    if (images.depth) std::memcpy(images.depth, depth.depth.data(), depth.depth.size() * 4);
    if (recorder_) {
      recorder_->onStep(agent::StepView{steps_.back(), frame, wantDepth ? &depth : nullptr});
      if (steps_.back().done) {
        agent::RunResult result;
        result.steps = steps_;
        result.reason = steps_.back().reason;
        const agent::RunDump d = recorder_->finish(result, run_, env_->world());
        dumped_ = recorder_->outDir();
        recorder_.reset();
      }
    }
  }

  Options options_;
  std::vector<sim::Episode> episodes_;
  std::optional<worlds::World> world_;
  std::string worldPath_;
  int index_ = -1;
  sim::ResolvedEpisode run_;
  std::unique_ptr<Worker> worker_;
  std::unique_ptr<agent::Environment> env_;
  std::unique_ptr<agent::RunRecorder> recorder_;
  std::optional<std::string> dumped_;
  std::vector<sim::StepRecord> steps_;
  agent::fast::ProgressTracker tracker_;
  std::atomic<bool> busy_{false};
  std::thread::id owner_;  // render_thread=False: the thread whose GL context it is
};

}  // namespace

void bindEnv(py::module_& m) {
  py::class_<Simulation>(m, "Simulation",
                         "The simulator and renderer behind fsdvln.Env (use Env; docs/python.md)")
      .def(py::init<const std::string&, const std::string&>(), py::arg("path"),
           py::arg("options") = "{}")
      .def_property_readonly("episodes", &Simulation::episodes)
      .def_property_readonly("index", &Simulation::index)
      .def_property_readonly("camera", &Simulation::camera)
      .def_property_readonly("frames", &Simulation::frames)
      .def_property_readonly("depth", &Simulation::depth)
      .def_property_readonly("convention", &Simulation::convention)
      .def_property_readonly("has_goal", &Simulation::hasGoal)
      .def_property_readonly_static("state_names",
                                    [](const py::object&) { return Simulation::stateNames(); })
      .def("reset", &Simulation::reset, py::arg("index"), py::arg("dump"), py::arg("force"),
           py::arg("rgb"), py::arg("depth"))
      .def("step", &Simulation::step, py::arg("action"), py::arg("rgb"), py::arg("depth"))
      .def("state", &Simulation::state)
      .def("actions", &Simulation::actions)
      .def("episode", &Simulation::episode)
      .def("distance_to_goal", &Simulation::distanceToGoal)
      .def("metrics", &Simulation::metrics)
      .def("record", &Simulation::record)
      .def("dumped", &Simulation::dumped);
}

}  // namespace fsd::python
