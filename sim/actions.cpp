#include "sim/actions.h"

#include "core/error.h"

namespace fsd::sim {

namespace {
struct ActionInfo {
  const char* name;
  int openfly;
  ActionEffect effect;
};
// Indexed by our id; the table of DESIGN.md.
constexpr ActionInfo kInfo[kActionCount] = {
    {"stop", 0, {0, 0, 0}},         {"forward_3", 1, {3, 0, 0}}, {"turn_left", 2, {0, 0, 30}},
    {"turn_right", 3, {0, 0, -30}}, {"ascend", 4, {0, 3, 0}},    {"descend", 5, {0, -3, 0}},
    {"forward_6", 8, {6, 0, 0}},    {"forward_9", 9, {9, 0, 0}},
};
const ActionInfo& info(Action a) {
  return kInfo[static_cast<int>(a)];
}
}  // namespace

int actionId(Action a) {
  return static_cast<int>(a);
}
int openFlyId(Action a) {
  return info(a).openfly;
}
const char* toString(Action a) {
  return info(a).name;
}
ActionEffect actionEffect(Action a) {
  return info(a).effect;
}

std::optional<Action> actionFromId(int id) {
  if (id < 0 || id >= kActionCount) return std::nullopt;
  return static_cast<Action>(id);
}

std::optional<Action> actionFromOpenFlyId(int id) {
  for (Action a : kAllActions) {
    if (openFlyId(a) == id) return a;
  }
  return std::nullopt;
}

std::optional<Action> parseAction(const std::string& name) {
  for (Action a : kAllActions) {
    if (name == toString(a)) return a;
  }
  return std::nullopt;
}

std::string actionNameList() {
  std::string s;
  for (Action a : kAllActions) {
    if (!s.empty()) s += ", ";
    s += toString(a);
  }
  return s;
}

Action requireAction(const std::string& name) {
  const auto a = parseAction(name);
  if (!a) throw Error("unknown action '" + name + "' (valid: " + actionNameList() + ")");
  return *a;
}

std::vector<Action> requireActionList(const std::string& text) {
  std::vector<Action> out;
  if (text.empty()) return out;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = text.find(',', begin);
    const std::string item =
        text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    if (item.empty()) {
      throw Error("empty action in '" + text + "' (valid: " + actionNameList() + ")");
    }
    out.push_back(requireAction(item));
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return out;
}

}  // namespace fsd::sim
