#include "agent/runtime/fly_session.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <istream>
#include <opencv2/core.hpp>
#include <ostream>
#include <sstream>

#include "agent/runtime/scenario.h"
#include "core/error.h"
#include "core/text.h"
#include "render/image_io.h"
#include "render/top_down_map.h"
#include "worlds/describe.h"
#include "worlds/geometry.h"

namespace fsd::agent {
namespace {

std::string fmtPos(const worlds::Vec3& p) {
  return "(" + fixed(p.x) + ", " + fixed(p.y) + ", " + fixed(p.z) + ")";
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

// Compass direction of a bearing, for people reading `status`.
std::string compass(double dx, double dy) {
  static const char* names[8] = {"east", "north-east", "north", "north-west",
                                 "west", "south-west", "south", "south-east"};
  double deg = worlds::radToDeg(std::atan2(dy, dx));
  if (deg < 0) deg += 360;
  return names[static_cast<int>(std::floor((deg + 22.5) / 45.0)) % 8];
}

// What the input or a file said, echoed back: printable and short.
std::string echo(const std::string& text) {
  return printable(text, 120);
}

}  // namespace

void validateFlyConfig(const FlyConfig& c) {
  if (!(std::isfinite(c.clearance_warning_m) && c.clearance_warning_m > 0)) {
    throw Error("fly: clearance_warning_m: expected a finite number of metres > 0, got " +
                format("%g", c.clearance_warning_m));
  }
}

sim::FilePose defaultFlyStart(const worlds::World& world) {
  sim::FilePose p;
  if (!world.streets.empty()) {
    const worlds::Street& s = world.streets.front();
    p.position = {(s.from.x + s.to.x) / 2, (s.from.y + s.to.y) / 2, 20};
    p.yaw_deg = worlds::wrapDeg(worlds::radToDeg(std::atan2(s.to.y - s.from.y, s.to.x - s.from.x)));
  } else {
    p.position = {(world.bounds.min.x + world.bounds.max.x) / 2,
                  (world.bounds.min.y + world.bounds.max.y) / 2, 20};
  }
  return p;
}

bool flyKeyAction(const std::string& word, sim::Action* action) {
  static const std::pair<const char*, sim::Action> keys[] = {
      {"w", sim::Action::Forward3}, {"W", sim::Action::Forward9},  {"e", sim::Action::Forward6},
      {"a", sim::Action::TurnLeft}, {"d", sim::Action::TurnRight}, {"r", sim::Action::Ascend},
      {"f", sim::Action::Descend}};
  for (const auto& [key, a] : keys) {
    if (word == key) {
      *action = a;
      return true;
    }
  }
  if (const auto a = sim::parseAction(word)) {
    *action = *a;
    return true;
  }
  return false;
}

FlySession::FlySession(worlds::World world, FlyConfig config)
    : config_(std::move(config)), env_(std::move(world), config_.env) {
  validateFlyConfig(config_);
  replay();
}

FlySession::~FlySession() = default;

void FlySession::replay() {
  sim::Simulator& s = env_.sim();
  s.reset(config_.start, std::nullopt, config_.max_steps);
  for (sim::Action a : actions_) {
    if (s.done()) break;
    s.step(a);
  }
}

std::string FlySession::helpText() {
  return "moves:    w forward_3 | e forward_6 | W forward_9 | a turn_left | d turn_right |\n"
         "          r ascend | f descend | stop   (action names work too)\n"
         "pictures: snap (the current frame) | depth (ray-cast depth) | map (top-down, with the "
         "flight)\n"
         "other:    status | undo | save FILE (a scenario that `fsdvln play` replays) | help | "
         "quit\n";
}

std::string FlySession::banner() {
  const sim::StepRecord& r = env_.sim().last();
  std::string out = "fsdvln fly: " + printable(config_.world_file) + ", " +
                    std::to_string(env_.world().buildings.size()) +
                    " buildings. Type help for the keys.\n";
  out += "start " + fmtPos(r.position) + " yaw " + fixed(r.yaw_deg) + "\n";
  if (r.done) out += moveReport(r);
  return out;
}

std::string FlySession::moveReport(const sim::StepRecord& r) const {
  std::string out = "step " + std::to_string(r.step) +
                    (r.action ? std::string(" ") + sim::toString(*r.action) : std::string()) +
                    ": " + fmtPos(r.position) + " yaw " + fixed(r.yaw_deg) + ", altitude " +
                    fixed(r.altitude_m) + " m, clearance " +
                    (r.clearance_m ? fixed(*r.clearance_m) + " m" : std::string("-")) + "\n";
  if (r.collided && r.contact) {
    const worlds::Building* b = env_.world().find(r.contact->building);
    out += "collision: hit " +
           (b ? echo(b->id) + " (" + printable(worlds::describe(*b), 400) + ")"
              : std::string("the ground")) +
           " at " + fmtPos(r.contact->point) + "; the flight has ended (undo to go back)\n";
  } else if (r.done) {
    out += std::string("the flight has ended: ") + sim::toString(r.reason) + " (undo to go back)\n";
  } else if (r.clearance_m && *r.clearance_m < config_.clearance_warning_m) {
    out += "warning: clearance " + fixed(*r.clearance_m) + " m, under " +
           fixed(config_.clearance_warning_m) + " m\n";
  }
  return out;
}

std::string FlySession::statusText() const {
  const sim::StepRecord& r = env_.sim().last();
  std::string out = "pose " + fmtPos(r.position) + " yaw " + fixed(r.yaw_deg) + ", altitude " +
                    fixed(r.altitude_m) + " m, clearance " +
                    (r.clearance_m ? fixed(*r.clearance_m) + " m" : std::string("-")) + ", step " +
                    std::to_string(r.step) + ", sim time " + fixed(r.sim_time_s) + " s\n";
  // The nearest buildings by exact distance to their primitives.
  const auto& prims = env_.sim().primitives();
  std::vector<std::pair<double, int>> nearest;
  std::vector<double> best(env_.world().buildings.size(), 1e300);
  for (const worlds::Primitive& p : prims) {
    const double d = worlds::distance(p, r.position);
    if (p.building >= 0) best[p.building] = std::min(best[p.building], d);
  }
  for (std::size_t i = 0; i < best.size(); ++i) nearest.emplace_back(best[i], static_cast<int>(i));
  std::sort(nearest.begin(), nearest.end());
  const std::size_t n = std::min<std::size_t>(3, nearest.size());
  for (std::size_t i = 0; i < n; ++i) {
    const worlds::Building& b = env_.world().buildings[nearest[i].second];
    out += "  " + echo(b.id) + " " + fixed(nearest[i].first) + " m " +
           compass(b.center.x - r.position.x, b.center.y - r.position.y) + ": " +
           printable(worlds::describe(b), 400) + "\n";
  }
  if (r.done) out += std::string("the flight has ended: ") + sim::toString(r.reason) + "\n";
  return out;
}

std::string FlySession::picturePath(const std::string& kind) {
  // Made on the first picture, so that a flight without one leaves no folder behind; a folder
  // that cannot be made fails this picture only, and the flight goes on.
  std::error_code ec;
  std::filesystem::create_directories(config_.out_dir, ec);
  if (!std::filesystem::is_directory(config_.out_dir)) {
    throw Error(config_.out_dir + ": cannot make the picture folder (--out): " +
                (ec ? ec.message() : std::string("a file is in the way")));
  }
  char name[64];
  std::snprintf(name, sizeof name, "%s_%04d.png", kind.c_str(), env_.sim().last().step);
  ++pictures_;
  return (std::filesystem::path(config_.out_dir) / name).string();
}

std::string FlySession::handle(const std::string& raw, bool* quit) {
  *quit = false;
  const std::string line = trim(raw);
  if (line.empty()) return "";
  std::istringstream words(line);
  std::string cmd;
  words >> cmd;
  std::string arg;
  std::getline(words, arg);
  arg = trim(arg);
  try {
    sim::Action action;
    if (flyKeyAction(cmd, &action)) {
      if (!arg.empty()) return "error: '" + echo(cmd) + "' takes no argument\n";
      sim::Simulator& s = env_.sim();
      if (s.done()) {
        return "the flight has ended (" + std::string(sim::toString(s.last().reason)) +
               "); undo to go back, or quit\n";
      }
      actions_.push_back(action);
      return moveReport(s.step(action));
    }
    if (cmd == "quit" || cmd == "exit" || cmd == "q") {
      *quit = true;
      return "bye\n";
    }
    if (cmd == "help" || cmd == "?") return helpText();
    if (cmd == "status") return statusText();
    if (cmd == "undo") {
      if (actions_.empty()) return "nothing to undo\n";
      const sim::Action undone = actions_.back();
      actions_.pop_back();
      replay();
      return std::string("undid ") + sim::toString(undone) + "; " + moveReport(env_.sim().last());
    }
    if (cmd == "snap") {
      const std::string path = picturePath("snap");
      render::writePng(path, env_.frame());
      return "wrote " + path + "\n";
    }
    if (cmd == "depth") {
      const std::string path = picturePath("depth");
      const sim::DepthImage d = env_.depth();
      const cv::Mat m(d.height, d.width, CV_32F, const_cast<float*>(d.depth.data()));
      render::writePng(path, render::colorizeDepth(m, config_.env.camera.max_range));
      return "wrote " + path + "\n";
    }
    if (cmd == "map") {
      const std::string path = picturePath("map");
      render::MapOverlay overlay;
      for (const sim::StepRecord& r : env_.sim().records()) {
        overlay.executed_path.push_back({r.position.x, r.position.y});
        if (r.contact) overlay.collisions.push_back({r.contact->point.x, r.contact->point.y});
      }
      overlay.start = overlay.executed_path.front();
      overlay.start_yaw = worlds::degToRad(config_.start.yaw_deg);
      render::writePng(path, render::TopDownMap(env_.world()).draw(overlay));
      return "wrote " + path + "\n";
    }
    if (cmd == "save") {
      if (arg.empty()) return "error: save needs a file name: save FILE\n";
      namespace fs = std::filesystem;
      Scenario s;
      const fs::path target = fs::absolute(arg);
      s.world = fs::relative(fs::absolute(config_.world_file), target.parent_path()).string();
      s.start = config_.start;
      s.script = actions_;
      s.max_steps = config_.max_steps;
      s.camera = config_.env.camera;
      s.camera_given = true;
      saveScenario(s, arg);
      return "wrote " + echo(arg) + " (" + std::to_string(actions_.size()) +
             " actions; fsdvln play replays it)\n";
    }
    return "error: unknown command '" + echo(cmd) + "' (type help)\n";
  } catch (const Error& e) {
    return "error: " + printable(e.what()) + "\n";
  } catch (const std::filesystem::filesystem_error& e) {
    return "error: " + printable(e.what()) + "\n";
  }
}

int FlySession::run(std::istream& in, std::ostream& out, std::ostream* err) {
  out << banner() << std::flush;
  std::string line;
  while (true) {
    out << "> " << std::flush;
    if (!std::getline(in, line)) {
      out << "\n";
      break;
    }
    bool quit = false;
    const std::string answer = handle(line, &quit);
    std::ostream& to = err && answer.rfind("error: ", 0) == 0 ? *err : out;
    to << answer << std::flush;
    if (quit) break;
  }
  return 0;
}

}  // namespace fsd::agent
