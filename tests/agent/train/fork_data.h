// The fork episodes the trainers' tests learn from (test_trainer.cpp, test_baseline_trainer.cpp).
#pragma once

#include <cmath>

#include "agent/train/samples.h"
#include "support/support.h"
#include "worlds/world_json.h"

namespace fsd::test {

namespace train = fsd::agent::train;
using fsd::sim::Action;

// Nine episodes from one start: "X, then Y, then stop" for X, Y in {fly forward, turn left,
// climb}. Without the instruction the first two actions can only be guessed (3 of the 9 first
// actions and 3 of the 9 second ones at best), so a model that reads it scores >= 95 % and one
// that does not at most 15 / 27 = 56 %.
inline std::vector<fsd::sim::Episode> forkEpisodes() {
  const std::vector<std::pair<const char*, Action>> moves = {{"fly forward", Action::Forward9},
                                                             {"turn left", Action::TurnLeft},
                                                             {"climb", Action::Ascend}};
  std::vector<fsd::sim::Episode> out;
  for (const auto& [xt, xa] : moves)
    for (const auto& [yt, ya] : moves) {
      fsd::sim::Episode e;
      e.episode_id = "fork_" + std::to_string(out.size());
      e.world = "park";
      e.instruction = std::string(xt) + ", then " + yt + ", then stop";
      e.start = {{0, 0, 50}, 0};
      e.reference_actions = {xa, ya, Action::Stop};
      fsd::sim::FilePose p = e.start;
      e.reference_path.push_back(p);
      for (Action a : {xa, ya}) {
        const auto fx = fsd::sim::actionEffect(a);
        const double yaw = fsd::worlds::degToRad(p.yaw_deg);
        p.position.x += fx.forward_m * std::cos(yaw);
        p.position.y += fx.forward_m * std::sin(yaw);
        p.position.z += fx.up_m;
        p.yaw_deg += fx.yaw_deg;
        e.reference_path.push_back(p);
      }
      e.goal = {p.position, 20};
      out.push_back(e);
    }
  return out;
}

inline train::TrainData forkData(int maxTokens) {
  const auto eps = forkEpisodes();
  std::vector<std::string> texts;
  for (const auto& e : eps) texts.push_back(e.instruction);
  return train::makeTrainData(eps,
                              {{"park", fsd::worlds::loadWorld(fsd::test::exampleWorld("park"))}},
                              fsd::instructions::Tokenizer::build(texts), maxTokens);
}

}  // namespace fsd::test
