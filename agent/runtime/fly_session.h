// Interactive flight in the terminal (`fsdvln fly`): a loop that reads action names and short
// keys from a stream and answers on another, so that it works from a keyboard and from a pipe
// alike (and can be scripted and tested). `save FILE` writes the flight so far as a scenario
// that `fsdvln play` reproduces exactly.
#pragma once

#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "agent/runtime/environment.h"
#include "sim/episode.h"

namespace fsd::agent {

struct FlyConfig {
  std::string world_file;  // as the user named it; `save` writes it relative to the scenario
  sim::FilePose start;
  std::string out_dir = "fly-output";  // where snap, depth and map write their pictures
  double clearance_warning_m = 5;      // a move ending closer than this to a building warns
  int max_steps = 1000;                // a hand flight is long; the data sets' limit is 100
  EnvironmentConfig env;
};

// Throws fsd::Error "fly: FIELD: expected ..., got ..." for a config no flight can use: a
// clearance warning that is not a finite number > 0.
void validateFlyConfig(const FlyConfig& config);

class FlySession {
 public:
  // Throws as validateFlyConfig does.
  FlySession(worlds::World world, FlyConfig config);
  ~FlySession();

  // Reads commands until `quit` or the end of the input; returns the exit code (0). Answers go
  // to `out`, those that are errors ("error: ...") to `err` when given, so that a pipe's reader
  // can tell them apart; the flight goes on after an error either way.
  int run(std::istream& in, std::ostream& out, std::ostream* err = nullptr);
  // Handles one command line and returns the answer (lines ending in '\n'); sets *quit. What
  // came from the world file or the input line is made printable (fsd::printable) and cut, so
  // that a building id cannot forge a line or send escape codes to the terminal.
  std::string handle(const std::string& line, bool* quit);
  // The greeting: where the UAV is and how to get help.
  std::string banner();

  const std::vector<sim::Action>& actions() const { return actions_; }
  static std::string helpText();

 private:
  std::string moveReport(const sim::StepRecord& r) const;
  std::string statusText() const;
  std::string picturePath(const std::string& kind);
  void replay();

  FlyConfig config_;
  Environment env_;
  std::vector<sim::Action> actions_;
  int pictures_ = 0;
};

// Where a hand flight starts when no --start is given: above the middle of the first street,
// 20 m up, heading along it; the middle of the bounds when there is no street.
sim::FilePose defaultFlyStart(const worlds::World& world);

// The short keys: w forward_3, W forward_9, e forward_6, a turn_left, d turn_right, r ascend,
// f descend; action names work too. Returns false for anything else.
bool flyKeyAction(const std::string& word, sim::Action* action);

}  // namespace fsd::agent
