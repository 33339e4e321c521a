#include <catch2/catch.hpp>

#include "core/error.h"
#include "sim/actions.h"

using namespace fsd::sim;

TEST_CASE("the 8 primitives have DESIGN.md's ids, names and OpenFly ids", "[sim][actions]") {
  const char* names[] = {"stop",   "forward_3", "turn_left", "turn_right",
                         "ascend", "descend",   "forward_6", "forward_9"};
  const int openfly[] = {0, 1, 2, 3, 4, 5, 8, 9};
  for (int id = 0; id < kActionCount; ++id) {
    const Action a = *actionFromId(id);
    CHECK(actionId(a) == id);
    CHECK(std::string(toString(a)) == names[id]);
    CHECK(openFlyId(a) == openfly[id]);
    CHECK(parseAction(names[id]) == a);
    CHECK(actionFromOpenFlyId(openfly[id]) == a);
  }
  CHECK_FALSE(actionFromId(8));
  CHECK_FALSE(actionFromOpenFlyId(6));
  CHECK(actionEffect(Action::Forward9).forward_m == 9);
  CHECK(actionEffect(Action::TurnLeft).yaw_deg == 30);
  CHECK(actionEffect(Action::TurnRight).yaw_deg == -30);
  CHECK(actionEffect(Action::Descend).up_m == -3);
}

TEST_CASE("an unknown action name is a one-line error listing the valid names", "[sim][actions]") {
  CHECK(requireActionList("forward_9,turn_left,stop") ==
        std::vector<Action>{Action::Forward9, Action::TurnLeft, Action::Stop});
  try {
    requireActionList("forward_9,fly_up");
    FAIL("no error");
  } catch (const fsd::Error& e) {
    const std::string msg = e.what();
    CHECK(msg.find("'fly_up'") != std::string::npos);
    CHECK(
        msg.find("stop, forward_3, turn_left, turn_right, ascend, descend, forward_6, forward_9") !=
        std::string::npos);
    CHECK(msg.find('\n') == std::string::npos);
  }
  CHECK_THROWS_AS(requireActionList("forward_9,,stop"), fsd::Error);
}
