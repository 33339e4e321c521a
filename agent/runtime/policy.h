// Policies: observation in, action out, and the registry that makes them by name. The runner
// asks each policy whether it needs frames or depth, so that runs without images never create a
// GL context. Script and oracle playback live here; learned policies (reactive, fsd) join behind
// the same interface by registering from their own files.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/actions.h"
#include "sim/episode.h"
#include "sim/step_record.h"

namespace cv {
class Mat;
}
namespace fsd::sim {
struct DepthImage;
}

namespace fsd::agent {

// What a policy sees at each step; images only when it asked for them.
struct Observation {
  const sim::StepRecord* record = nullptr;  // the current waypoint (step 0: the start)
  const cv::Mat* rgb = nullptr;             // CV_8UC3 RGB frame, when needsFrames()
  const sim::DepthImage* depth = nullptr;   // ray-cast depth, when needsDepth()
};

class Policy {
 public:
  virtual ~Policy() = default;
  virtual std::string name() const = 0;
  virtual bool needsFrames() const { return false; }
  virtual bool needsDepth() const { return false; }
  // The episode about to run. A learned policy reads its instruction and start, never its goal
  // or reference (DESIGN.md); oracle playback is the one that replays the reference.
  virtual void reset(const sim::Episode& episode) = 0;
  // The next action; nullopt when the policy has nothing more to say (a script that ran out).
  virtual std::optional<sim::Action> act(const Observation& observation) = 0;
};

// Plays a fixed list of actions, then falls silent.
class ScriptPolicy : public Policy {
 public:
  explicit ScriptPolicy(std::vector<sim::Action> actions) : actions_(std::move(actions)) {}
  std::string name() const override { return "script"; }
  void reset(const sim::Episode&) override { next_ = 0; }
  std::optional<sim::Action> act(const Observation&) override;
  const std::vector<sim::Action>& actions() const { return actions_; }

 private:
  std::vector<sim::Action> actions_;
  std::size_t next_ = 0;
};

// Plays the episode's reference actions (oracle playback of a data set episode). reset()
// throws fsd::Error when the episode has none.
class OraclePolicy : public Policy {
 public:
  std::string name() const override { return "oracle"; }
  void reset(const sim::Episode& episode) override;
  std::optional<sim::Action> act(const Observation&) override;

 private:
  std::vector<sim::Action> actions_;
  std::size_t next_ = 0;
};

// What a policy is made from; each policy takes what it needs and refuses what it lacks.
struct PolicyOptions {
  std::optional<std::vector<sim::Action>> script;  // the script policy's actions
  std::string model_path;                          // a learned policy's model file
};

using PolicyFactory = std::function<std::unique_ptr<Policy>(const PolicyOptions&)>;

// Adds a policy to the registry; a second registration of a name throws fsd::Error. It returns
// true so that a policy's own file can register from a static initialiser:
//   static const bool registered = fsd::agent::registerPolicy("fsd", makeFsdPolicy);
// The libraries are static archives, which drop an object file that nothing refers to: a file
// that only registers must be linked whole (CMake's $<LINK_LIBRARY:WHOLE_ARCHIVE,...>) or be
// referred to from elsewhere.
bool registerPolicy(const std::string& name, PolicyFactory factory);
// Throws fsd::Error "unknown policy 'NAME' (valid: oracle, script)" for a name not registered.
std::unique_ptr<Policy> makePolicy(const std::string& name, const PolicyOptions& options = {});
// The registered names, sorted.
std::vector<std::string> policyNames();

}  // namespace fsd::agent
