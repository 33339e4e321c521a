// The instruction writer: turns a reference (merged actions and the poses they pass through)
// into English a person could follow, clause by clause, each clause recording the span of
// actions it describes. Four template families (narrative, landmark-first, goal-first,
// step-by-step), synonyms and clause orders, all drawn from the episode's own seed.
#pragma once

#include <string>
#include <vector>

#include "core/random.h"
#include "instructions/landmarks.h"
#include "sim/episode.h"

namespace fsd::instructions {

inline constexpr int kTemplateFamilies = 4;

struct Route {
  std::vector<sim::Action> actions;  // merged, ending with stop
  std::vector<sim::FilePose> poses;  // poses[i]: the pose before actions[i]
  bool ground_start = false;         // the UAV starts on the ground and climbs first
  int target = -1;                   // the building the goal is beside
};

struct WrittenInstruction {
  std::string text;                    // the clauses' texts joined by spaces
  std::vector<sim::Clause> clauses;    // in action order, covering every action once
  std::vector<std::string> landmarks;  // ids of the buildings named, the target last
  int family = 0;
};

// `family` < 0 draws one from `rng`.
WrittenInstruction writeInstruction(const Landmarks& landmarks, const Route& route, Rng& rng,
                                    int family = -1);

}  // namespace fsd::instructions
