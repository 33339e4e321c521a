// Policies: observation in, action out. The runner asks each policy whether it needs frames or
// depth, so that runs without images never create a GL context. Script and oracle playback live
// here; learned policies (reactive, fsd) join behind the same interface.
#pragma once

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

// What a policy learns at the start of an episode.
struct EpisodeContext {
  std::string instruction;
  sim::FilePose start;
  std::optional<sim::Goal> goal;
  const sim::Episode* episode = nullptr;  // the data set episode, when there is one
};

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
  virtual void reset(const EpisodeContext& context) = 0;
  // The next action; nullopt when the policy has nothing more to say (a script that ran out).
  virtual std::optional<sim::Action> act(const Observation& observation) = 0;
};

// Plays a fixed list of actions, then falls silent.
class ScriptPolicy : public Policy {
 public:
  explicit ScriptPolicy(std::vector<sim::Action> actions) : actions_(std::move(actions)) {}
  std::string name() const override { return "script"; }
  void reset(const EpisodeContext&) override { next_ = 0; }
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
  void reset(const EpisodeContext& context) override;
  std::optional<sim::Action> act(const Observation&) override;

 private:
  std::vector<sim::Action> actions_;
  std::size_t next_ = 0;
};

}  // namespace fsd::agent
