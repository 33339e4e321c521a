// Policies: observation in, action out, and the registry that makes them by name. The runner
// asks each policy whether it needs frames or depth, so that runs without images never create a
// GL context. Script and oracle playback live here; learned policies (fsd, later the baselines)
// join behind the same interface by registering from their own files.
//
// What a policy may know (DESIGN.md): the instruction, its frames, its own state relative to
// the start and its previous actions — never the goal, the reference path or the reference
// actions. The types enforce it: reset() gets a PolicyContext, which has no field for any of
// them, and an Observation holds the step record (which has none either) and the images. Oracle
// playback, the one policy that replays the reference, gets it at construction.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/actions.h"
#include "sim/episode.h"
#include "sim/step_record.h"
#include "worlds/camera.h"

namespace cv {
class Mat;
}
namespace fsd::sim {
struct DepthImage;
}
namespace fsd::agent::model {
class FsdModel;
}
namespace fsd::agent::baselines {
class BaselineModel;
}

namespace fsd::agent {

// What every policy learns of the episode about to run: no goal, no reference (see above).
struct PolicyContext {
  std::string instruction;
  sim::FilePose start;
  int max_steps = sim::kDefaultMaxSteps;
};
// The context of an episode as a run plays it.
PolicyContext policyContext(const sim::ResolvedEpisode& episode);

// The grey of a blanked frame (every channel of every pixel): what a policy sees with
// --blank-frames (agent/eval) and the dual-system runtime's slow system with blank_frames.
inline constexpr int kBlankFrameLevel = 128;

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
  // The camera the policy's frames are rendered with; nullopt: the run's camera (the
  // scenario's). A learned model asks for its own input size (FsdPolicy: 96 x 96), so that its
  // frames are rendered at that size, never resized, whatever size the run dump's frames have.
  virtual std::optional<worlds::CameraConfig> camera() const { return std::nullopt; }
  // True for a policy that computes its actions (fsd, the baselines): the runner measures each
  // act() call as the step's decision_ms. Playback (script, oracle) costs nothing by definition.
  virtual bool timesDecisions() const { return false; }
  virtual void reset(const PolicyContext& context) = 0;
  // The next action; nullopt when the policy has nothing more to say (a script that ran out).
  virtual std::optional<sim::Action> act(const Observation& observation) = 0;
  // The version of the semantic features (VL_sf) behind the action act() last returned, for
  // the step record's vlsf_version; nullopt for a policy without them.
  virtual std::optional<std::uint64_t> vlsfVersion() const { return std::nullopt; }
  // Called by the runner with the record of the move act() last chose, once the simulator has
  // made it: a wrapper adds what it did (the safety shield its intervention, fault injection the
  // frame's age) and passes the record on to the policy it wraps.
  virtual void annotate(sim::StepRecord& /*record*/) const {}
};

// A policy around another, forwarding everything to it: a wrapper (the safety shield, fault
// injection, blank frames) overrides only what it changes, and passes annotate() on.
class PolicyWrapper : public Policy {
 public:
  explicit PolicyWrapper(std::unique_ptr<Policy> inner) : inner_(std::move(inner)) {}
  std::string name() const override { return inner_->name(); }
  bool needsFrames() const override { return inner_->needsFrames(); }
  bool needsDepth() const override { return inner_->needsDepth(); }
  std::optional<worlds::CameraConfig> camera() const override { return inner_->camera(); }
  bool timesDecisions() const override { return inner_->timesDecisions(); }
  void reset(const PolicyContext& context) override { inner_->reset(context); }
  std::optional<sim::Action> act(const Observation& observation) override {
    return inner_->act(observation);
  }
  std::optional<std::uint64_t> vlsfVersion() const override { return inner_->vlsfVersion(); }
  void annotate(sim::StepRecord& record) const override { inner_->annotate(record); }

 protected:
  Policy& inner() { return *inner_; }
  const Policy& inner() const { return *inner_; }

 private:
  std::unique_ptr<Policy> inner_;
};

// Plays a fixed list of actions, then falls silent.
class ScriptPolicy : public Policy {
 public:
  explicit ScriptPolicy(std::vector<sim::Action> actions) : actions_(std::move(actions)) {}
  std::string name() const override { return "script"; }
  void reset(const PolicyContext&) override { next_ = 0; }
  std::optional<sim::Action> act(const Observation&) override;
  const std::vector<sim::Action>& actions() const { return actions_; }

 private:
  std::vector<sim::Action> actions_;
  std::size_t next_ = 0;
};

// Plays an episode's reference actions (oracle playback of a data set episode), given at
// construction: the reference never travels through the context. Throws fsd::Error when there
// are none, naming the episode when `episode_id` is given.
class OraclePolicy : public Policy {
 public:
  explicit OraclePolicy(std::vector<sim::Action> reference_actions,
                        const std::string& episode_id = "");
  std::string name() const override { return "oracle"; }
  void reset(const PolicyContext&) override { next_ = 0; }
  std::optional<sim::Action> act(const Observation&) override;

 private:
  std::vector<sim::Action> actions_;
  std::size_t next_ = 0;
};

// What a policy is made from; each policy takes what it needs and refuses what it lacks.
struct PolicyOptions {
  std::optional<std::vector<sim::Action>> script;  // the script policy's actions
  // The oracle's reference actions: playScenario fills them for the oracle only, so that no
  // other policy is ever handed the reference.
  std::optional<std::vector<sim::Action>> reference_actions;
  std::string episode_id;  // names the episode in the oracle's error
  std::string model_path;  // a learned policy's model file
  // The model of model_path, already loaded: an evaluation loads it once and its episodes'
  // policies share it (a model is read-only while it flies). Empty: the factory loads model_path.
  std::shared_ptr<const model::FsdModel> model;
  // A baseline's model (agent/baselines), shared in the same way.
  std::shared_ptr<const baselines::BaselineModel> baseline;
  // The vocabulary of the episodes' data set (DIR/vocab.json beside the episode file), when
  // there is one: a learned policy refuses a model made for another vocabulary.
  std::string dataset_vocab_path;
  std::uint64_t seed = 0;  // a sampling policy's seed (fsd: mixSeed(seed, step) per call)
  int sample_steps = 0;    // fsd: DDIM passes per call, 0 = the model's K
};

using PolicyFactory = std::function<std::unique_ptr<Policy>(const PolicyOptions&)>;
// Loads what every episode's policy shares (its model file, once) into the options.
using PolicyLoader = std::function<void(PolicyOptions&)>;

// Adds a policy to the registry; a second registration of a name throws fsd::Error. It returns
// true so that a policy's own file can register from a static initialiser:
//   static const bool registered = fsd::agent::registerPolicy("fsd", makeFsdPolicy);
// A file that only registers is named by nothing, so a static archive would drop it: the
// runtime is an object library (agent/runtime/CMakeLists.txt), linked whole.
bool registerPolicy(const std::string& name, PolicyFactory factory, PolicyLoader loader = {});
// Runs the loader of policy `name`, if it has one, on `options` (an evaluation calls it once
// before its episodes); fsd::Error for an unknown name or a bad model file.
void preparePolicy(const std::string& name, PolicyOptions& options);
// Throws fsd::Error "unknown policy 'NAME' (valid: fsd, oracle, script)" for a name not
// registered.
std::unique_ptr<Policy> makePolicy(const std::string& name, const PolicyOptions& options = {});
// The registered names, sorted.
std::vector<std::string> policyNames();

}  // namespace fsd::agent
