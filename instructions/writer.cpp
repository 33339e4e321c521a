#include "instructions/writer.h"

#include <cctype>
#include <cmath>

#include "worlds/describe.h"

namespace fsd::instructions {

using sim::Action;

namespace {

enum class GroupKind { Up, Down, Forward, Left, Right, Stop };

struct Group {
  GroupKind kind;
  int first, last;  // action indices, inclusive
};

GroupKind kindOf(Action a) {
  switch (a) {
    case Action::Ascend: return GroupKind::Up;
    case Action::Descend: return GroupKind::Down;
    case Action::TurnLeft: return GroupKind::Left;
    case Action::TurnRight: return GroupKind::Right;
    case Action::Stop: return GroupKind::Stop;
    default: return GroupKind::Forward;
  }
}

std::vector<Group> groupsOf(const std::vector<Action>& actions) {
  std::vector<Group> out;
  for (int i = 0; i < static_cast<int>(actions.size()); ++i) {
    const GroupKind k = kindOf(actions[static_cast<std::size_t>(i)]);
    if (!out.empty() && out.back().kind == k && k != GroupKind::Stop) {
      out.back().last = i;
    } else {
      out.push_back({k, i, i});
    }
  }
  return out;
}

// One clause in the making: the groups it covers and what it says.
struct Span {
  int first = 0, last = 0;
  double forward_m = 0;
  int vertical = 0;         // net 3 m steps, + up
  double end_altitude = 0;  // after its vertical moves
  int turn_steps = 0;       // + left, - right (the turn ending the clause)
  bool climb_only = false;  // the take-off clause of a ground start
  bool final = false;       // ends with stop
  sim::FilePose turn_pose;  // where the turn happens
  sim::FilePose start_pose;
  std::optional<LandmarkMention> at_turn, passed;
};

const std::string& pick(Rng& rng, const std::vector<std::string>& options) {
  return rng.pick(options);
}

std::string capitalise(std::string s) {
  if (!s.empty()) s[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  return s;
}

int roundTo5(double v) {
  return std::max(5, static_cast<int>(std::lround(v / 5.0)) * 5);
}

std::string metres(double m) {
  return "about " + std::to_string(roundTo5(m)) + " metres";
}

std::string dirWord(int turn_steps) {
  return turn_steps > 0 ? "left" : "right";
}

std::string turnPhrase(int steps, Rng& rng, bool degrees) {
  const std::string d = dirWord(steps);
  const int n = std::abs(steps);
  if (degrees && n >= 2 && n <= 5) {
    return pick(rng, {"turn " + d + " by " + std::to_string(30 * n) + " degrees",
                      "turn " + std::to_string(30 * n) + " degrees to the " + d});
  }
  switch (n) {
    case 1:
      return pick(rng, {"bear slightly " + d, "veer a little to the " + d, "turn slightly " + d});
    case 2: return pick(rng, {"turn " + d, "bear " + d, "swing " + d});
    case 3: return pick(rng, {"turn " + d, "make a " + d + " turn", "take a " + d, "turn " + d});
    case 4:
    case 5: return pick(rng, {"turn sharply " + d, "make a sharp " + d + " turn"});
    default: return pick(rng, {"turn around to your " + d, "make a U-turn to the " + d});
  }
}

std::string verticalPhrase(const Span& s, bool ground, Rng& rng) {
  const std::string alt = metres(s.end_altitude);
  if (s.vertical > 0) {
    if (ground) {
      return pick(rng, {"take off and rise to " + alt, "lift off and climb to " + alt,
                        "take off and ascend to " + alt});
    }
    return pick(rng, {"rise to " + alt, "climb to " + alt, "go up to " + alt, "ascend to " + alt});
  }
  return pick(rng, {"descend to " + alt, "drop down to " + alt, "come down to " + alt});
}

std::string moveVerb(Rng& rng, bool first) {
  if (first) {
    return pick(rng, {"fly straight ahead", "fly forward", "go straight", "head forward",
                      "move ahead", "fly ahead"});
  }
  return pick(rng,
              {"keep going", "continue", "carry on", "keep flying", "fly on", "continue straight"});
}

std::string untilWords(Rng& rng) {
  return pick(rng, {"until you reach", "until you come to", "until you get to", "as far as"});
}

std::string mention(const LandmarkMention& m, Rng& rng) {
  return m.phrase + " " + placementWords(m.placement, rng.integer(0, 2));
}

std::string stopWords(Rng& rng) {
  return pick(rng, {"stop", "come to a stop", "stop and hover", "halt", "hover"});
}

std::string besideWords(Rng& rng) {
  return pick(rng, {"in front of", "beside", "next to", "right by", "close to"});
}

// The motion part of a clause (vertical change and the straight run), without the turn.
std::string motion(const Span& s, bool first, bool ground, Rng& rng, bool with_distance) {
  std::string out;
  if (s.vertical != 0) out = verticalPhrase(s, ground && first, rng);
  if (s.forward_m > 0) {
    if (!out.empty()) out += " and ";
    out += moveVerb(rng, first && s.vertical == 0);
    if (with_distance) out += " for " + metres(s.forward_m);
  }
  return out;
}

std::string turnClause(const Span& s, int family, bool first, bool ground, Rng& rng) {
  const bool deg = family == 3 && rng.chance(0.5);
  const std::string turn = turnPhrase(s.turn_steps, rng, deg);
  const bool has_motion = s.forward_m > 0 || s.vertical != 0;
  if (!has_motion) return turn;
  if (s.at_turn) {
    const std::string lm = mention(*s.at_turn, rng);
    if (s.forward_m == 0) {  // only a climb or descent before the turn: the landmark is beside it
      return motion(s, first, ground, rng, false) + " beside " + lm + ", then " + turn;
    }
    switch (family) {
      case 1:  // landmark first
        if (s.vertical == 0) {
          return pick(rng, {"when you reach " + lm + ", " + turn, "at " + lm + ", " + turn,
                            "once you come to " + lm + ", " + turn});
        }
        return motion(s, first, ground, rng, false) + "; at " + lm + ", " + turn;
      case 3:
        return motion(s, first, ground, rng, s.forward_m >= 15) + " to " + lm + " and " + turn;
      default:
        return motion(s, first, ground, rng, false) + " " + untilWords(rng) + " " + lm + ", then " +
               turn;
    }
  }
  return motion(s, first, ground, rng, s.forward_m > 0) +
         pick(rng, {", then ", " and then ", " and "}) + turn;
}

std::string finalClause(const Span& s, int family, bool first, bool ground,
                        const std::string& target, Rng& rng) {
  const std::string goal =
      family == 2 ? pick(rng, {"stop at your destination", "stop when you reach your destination",
                               "stop beside " + target})
                  : stopWords(rng) + " " + besideWords(rng) + " " + target;
  std::string out;
  if (s.passed) {
    const std::string past = pick(rng, {"past ", "by "}) + mention(*s.passed, rng);
    std::string lead = s.vertical != 0 ? verticalPhrase(s, ground && first, rng) + " and " : "";
    lead += first && s.vertical == 0 ? pick(rng, {"fly straight", "go straight", "fly"})
                                     : pick(rng, {"keep going", "continue", "fly on", "carry on"});
    out = lead + " " + past + " and " + goal;
  } else if (s.forward_m > 0 || s.vertical != 0) {
    out = motion(s, first, ground, rng, family == 3 || rng.chance(0.5)) + " and " + goal;
  } else {
    out = goal;
  }
  return out;
}

}  // namespace

WrittenInstruction writeInstruction(const Landmarks& landmarks, const Route& route, Rng& rng,
                                    int family) {
  WrittenInstruction w;
  w.family = family >= 0 ? family % kTemplateFamilies : rng.integer(0, kTemplateFamilies - 1);
  const std::vector<Group> groups = groupsOf(route.actions);
  const std::string target = landmarks.description(route.target);

  // Clauses end after each turn and at the stop; the take-off of a ground start is its own
  // clause in the step-by-step family.
  std::vector<Span> spans;
  Span cur;
  bool open = false;
  auto poseAt = [&](int i) { return route.poses[static_cast<std::size_t>(i)]; };
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    const Group& g = groups[gi];
    if (!open) {
      cur = Span();
      cur.first = g.first;
      cur.start_pose = poseAt(g.first);
      open = true;
    }
    cur.last = g.last;
    const int n = g.last - g.first + 1;
    switch (g.kind) {
      case GroupKind::Up:
      case GroupKind::Down: {
        cur.vertical += g.kind == GroupKind::Up ? n : -n;
        const std::size_t after = static_cast<std::size_t>(g.last) + 1;
        cur.end_altitude = after < route.poses.size() ? route.poses[after].position.z
                                                      : route.poses.back().position.z;
        if (gi == 0 && route.ground_start && w.family == 3) {
          cur.climb_only = true;
          spans.push_back(cur);
          open = false;
        }
        break;
      }
      case GroupKind::Forward:
        for (int i = g.first; i <= g.last; ++i) {
          cur.forward_m += sim::actionEffect(route.actions[static_cast<std::size_t>(i)]).forward_m;
        }
        break;
      case GroupKind::Left:
      case GroupKind::Right:
        cur.turn_steps = g.kind == GroupKind::Left ? n : -n;
        cur.turn_pose = poseAt(g.first);
        spans.push_back(cur);
        open = false;
        break;
      case GroupKind::Stop:
        cur.final = true;
        cur.turn_pose = poseAt(g.first);
        spans.push_back(cur);
        open = false;
        break;
    }
  }

  std::vector<int> named = {route.target};
  for (Span& s : spans) {
    if (s.turn_steps != 0) {
      s.at_turn = landmarks.forTurn(s.turn_pose.position, s.turn_pose.yaw_deg,
                                    s.start_pose.position, named);
      if (s.at_turn) named.push_back(s.at_turn->building);
    } else if (s.final && s.forward_m >= 24) {
      s.passed = landmarks.passedOn(s.start_pose.position, s.turn_pose.position,
                                    s.turn_pose.yaw_deg, named);
      if (s.passed) named.push_back(s.passed->building);
    }
  }

  static const std::vector<std::string> kOrdinals = {"first, ", "then ", "next, ", "after that, "};
  for (std::size_t i = 0; i < spans.size(); ++i) {
    const Span& s = spans[i];
    const bool first = i == 0;
    const bool ground = route.ground_start;
    std::string text;
    if (s.climb_only) {
      text = verticalPhrase(s, true, rng);
    } else if (s.final) {
      text = finalClause(s, w.family, first, ground, target, rng);
    } else {
      text = turnClause(s, w.family, first, ground, rng);
    }
    if (w.family == 3) {
      if (s.final && !first)
        text = pick(rng, {"finally, ", "lastly, ", "at the end, "}) + text;
      else
        text = (first ? kOrdinals[0] : kOrdinals[1 + (i % 3)]) + text;
    }
    if (w.family == 2 && first) {
      text = pick(rng, {"Your destination is " + target + ". ",
                        "You are heading for " + target + ". ", "Fly to " + target + ". "}) +
             capitalise(text);
    }
    text = capitalise(text) + ".";
    sim::Clause c;
    c.text = text;
    c.first = s.first;
    c.last = s.last;
    w.clauses.push_back(c);
    if (!w.text.empty()) w.text += " ";
    w.text += text;
  }
  for (std::size_t i = 1; i < named.size(); ++i) {
    w.landmarks.push_back(landmarks.sim().world().buildings[static_cast<std::size_t>(named[i])].id);
  }
  w.landmarks.push_back(
      landmarks.sim().world().buildings[static_cast<std::size_t>(route.target)].id);
  return w;
}

}  // namespace fsd::instructions
