#include "instructions/planner.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <queue>
#include <unordered_map>

namespace fsd::instructions {

using sim::Action;
using worlds::Vec3;

namespace {

// cos and sin of 30 deg x k as the simulator computes them (exact at multiples of 90 deg), so
// that a plan's poses are the poses a replay reaches.
struct HeadingTable {
  double c[12], s[12];
  HeadingTable() {
    for (int k = 0; k < 12; ++k) {
      const double d = 30.0 * k;
      if (k % 3 == 0) {
        const int q = k / 3;
        c[k] = q == 0 ? 1 : q == 2 ? -1 : 0;
        s[k] = q == 1 ? 1 : q == 3 ? -1 : 0;
      } else {
        c[k] = std::cos(worlds::degToRad(d));
        s[k] = std::sin(worlds::degToRad(d));
      }
    }
  }
};
const HeadingTable& table() {
  static const HeadingTable t;
  return t;
}

struct Node {
  PlanPose pose;
  double g = 0;
  int parent = -1;
  Action action = Action::Stop;
};

std::uint64_t keyOf(const PlanPose& p) {
  // 1 m cells in xy and 3 m levels: two routes that meet within a cell are the same state.
  const auto ix = static_cast<std::int64_t>(std::floor(p.position.x)) + (1 << 20);
  const auto iy = static_cast<std::int64_t>(std::floor(p.position.y)) + (1 << 20);
  const auto iz = static_cast<std::int64_t>(std::lround(p.position.z / 3.0)) + 512;
  return (static_cast<std::uint64_t>(ix) << 40) ^ (static_cast<std::uint64_t>(iy) << 16) ^
         (static_cast<std::uint64_t>(iz) << 4) ^ static_cast<std::uint64_t>(p.heading);
}

int headingSteps(int a, int b) {
  const int d = ((a - b) % 12 + 12) % 12;
  return std::min(d, 12 - d);
}

}  // namespace

double headingYawDeg(int heading) {
  return worlds::wrapDeg(30.0 * (((heading % 12) + 12) % 12));
}

int headingOf(double yaw_deg) {
  const long k = std::lround(worlds::wrapDeg(yaw_deg) / 30.0);
  return static_cast<int>(((k % 12) + 12) % 12);
}

PlanPose applyAction(const PlanPose& p, Action a) {
  PlanPose q = p;
  const sim::ActionEffect e = sim::actionEffect(a);
  if (e.yaw_deg > 0) q.heading = (p.heading + 1) % 12;
  if (e.yaw_deg < 0) q.heading = (p.heading + 11) % 12;
  if (e.forward_m != 0 || e.up_m != 0) {
    const auto& t = table();
    q.position =
        p.position + Vec3{e.forward_m * t.c[p.heading], e.forward_m * t.s[p.heading], e.up_m};
  }
  return q;
}

Planner::Planner(const sim::Simulator& sim, PlannerConfig config) : sim_(sim), config_(config) {}

bool Planner::validPoint(Vec3 p) const {
  if (p.z < config_.min_altitude_m - 1e-9 || p.z > config_.max_altitude_m + 1e-9) return false;
  if (!sim_.inBounds(p)) return false;
  return sim_.clearance(p) >= config_.clearance_margin_m;
}

bool Planner::validMove(Vec3 from, Vec3 to) const {
  return validPoint(to) && sim_.checkMove(from, to).free;
}

std::optional<PlanResult> Planner::plan(const PlanPose& start, Vec3 goal) const {
  const double tol = config_.goal_tolerance_m;
  auto reached = [&](const PlanPose& p) {
    const double dx = p.position.x - goal.x, dy = p.position.y - goal.y;
    return dx * dx + dy * dy <= tol * tol && std::abs(p.position.z - goal.z) <= 1.5;
  };
  auto heuristic = [&](const PlanPose& p) {
    const double dx = goal.x - p.position.x, dy = goal.y - p.position.y;
    const double dxy = std::sqrt(dx * dx + dy * dy);
    const double levels = std::floor(std::abs(goal.z - p.position.z) / 3.0 + 0.5);
    double h = std::max(0.0, dxy - tol) + levels * config_.vertical_cost;
    if (dxy > 2 * tol) {
      const int want = headingOf(worlds::radToDeg(std::atan2(dy, dx)));
      h += config_.turn_step_cost * std::max(0, headingSteps(want, p.heading) - 1);
    }
    return config_.heuristic_weight * h;
  };

  std::vector<Node> nodes;
  nodes.reserve(4096);
  std::unordered_map<std::uint64_t, int> best;  // state key -> node index with the lowest g
  best.reserve(8192);
  using Entry =
      std::pair<double, int>;  // f, node; ties by node index keep the search deterministic
  auto cmp = [](const Entry& a, const Entry& b) {
    return a.first != b.first ? a.first > b.first : a.second > b.second;
  };
  std::priority_queue<Entry, std::vector<Entry>, decltype(cmp)> open(cmp);

  nodes.push_back({start, 0, -1, Action::Stop});
  best[keyOf(start)] = 0;
  open.push({heuristic(start), 0});
  std::unordered_map<std::uint64_t, char> closed;
  closed.reserve(8192);

  static constexpr Action kMoves[] = {Action::Forward3, Action::TurnLeft, Action::TurnRight,
                                      Action::Ascend, Action::Descend};
  int expanded = 0;
  while (!open.empty()) {
    const int ni = open.top().second;
    open.pop();
    const Node cur = nodes[static_cast<std::size_t>(ni)];
    const std::uint64_t ck = keyOf(cur.pose);
    if (closed.count(ck)) continue;
    closed[ck] = 1;
    if (reached(cur.pose)) {
      PlanResult r;
      r.expanded = expanded;
      r.end = cur.pose;
      for (int i = ni; nodes[static_cast<std::size_t>(i)].parent >= 0;
           i = nodes[static_cast<std::size_t>(i)].parent) {
        r.actions.push_back(nodes[static_cast<std::size_t>(i)].action);
      }
      std::reverse(r.actions.begin(), r.actions.end());
      return r;
    }
    if (++expanded > config_.max_expanded) return std::nullopt;
    for (Action a : kMoves) {
      // Turning back on the previous turn undoes it: never useful.
      if ((a == Action::TurnLeft && cur.action == Action::TurnRight) ||
          (a == Action::TurnRight && cur.action == Action::TurnLeft) ||
          (a == Action::Ascend && cur.action == Action::Descend) ||
          (a == Action::Descend && cur.action == Action::Ascend)) {
        continue;
      }
      const PlanPose next = applyAction(cur.pose, a);
      const std::uint64_t k = keyOf(next);
      if (closed.count(k)) continue;
      double cost = 0;
      if (a == Action::Forward3)
        cost = 3;
      else if (a == cur.action)
        cost = config_.turn_step_cost;
      else if (a == Action::TurnLeft || a == Action::TurnRight)
        cost = config_.turn_start_cost;
      else
        cost = config_.vertical_cost;
      const double g = cur.g + cost;
      const auto it = best.find(k);
      if (it != best.end() && nodes[static_cast<std::size_t>(it->second)].g <= g) continue;
      if (a != Action::TurnLeft && a != Action::TurnRight &&
          !validMove(cur.pose.position, next.position)) {
        continue;
      }
      const int idx = static_cast<int>(nodes.size());
      nodes.push_back({next, g, ni, a});
      best[k] = idx;
      open.push({g + heuristic(next), idx});
    }
  }
  return std::nullopt;
}

std::vector<Action> mergeForwards(const std::vector<Action>& actions) {
  std::vector<Action> out;
  std::size_t i = 0;
  while (i < actions.size()) {
    if (actions[i] != Action::Forward3) {
      out.push_back(actions[i++]);
      continue;
    }
    std::size_t run = 0;
    while (i + run < actions.size() && actions[i + run] == Action::Forward3) ++run;
    i += run;
    for (; run >= 3; run -= 3) out.push_back(Action::Forward9);
    if (run == 2) out.push_back(Action::Forward6);
    if (run == 1) out.push_back(Action::Forward3);
  }
  return out;
}

}  // namespace fsd::instructions
