// The UAV's action set: the paper's 8 primitives (DESIGN.md, Action set) with their ids, names,
// OpenFly ids and effects. Every action is a waypoint; a turn changes only the yaw.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace fsd::sim {

enum class Action {
  Stop = 0,
  Forward3 = 1,
  TurnLeft = 2,
  TurnRight = 3,
  Ascend = 4,
  Descend = 5,
  Forward6 = 6,
  Forward9 = 7,
};

inline constexpr int kActionCount = 8;
inline constexpr std::array<Action, kActionCount> kAllActions = {
    Action::Stop,   Action::Forward3, Action::TurnLeft, Action::TurnRight,
    Action::Ascend, Action::Descend,  Action::Forward6, Action::Forward9};

// What an action does to the pose: metres along the heading, metres up, degrees of yaw
// (counter-clockwise positive).
struct ActionEffect {
  double forward_m = 0;
  double up_m = 0;
  double yaw_deg = 0;
};

int actionId(Action a);          // 0-7, our id
int openFlyId(Action a);         // 0, 1, 2, 3, 4, 5, 8, 9
const char* toString(Action a);  // "stop", "forward_3", ...
ActionEffect actionEffect(Action a);

std::optional<Action> actionFromId(int id);
std::optional<Action> actionFromOpenFlyId(int id);
std::optional<Action> parseAction(const std::string& name);
// "stop, forward_3, ..." for messages.
std::string actionNameList();
// Throws fsd::Error "unknown action 'NAME' (valid: stop, forward_3, ...)".
Action requireAction(const std::string& name);
// A comma-separated list such as "forward_9,turn_left,stop"; empty items are an error.
std::vector<Action> requireActionList(const std::string& text);

}  // namespace fsd::sim
