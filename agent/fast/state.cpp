#include "agent/fast/state.h"

#include <cmath>

namespace fsd::agent::fast {

const std::array<const char*, kStateDim>& stateDimNames() {
  static const std::array<const char*, kStateDim> names = {
      "forward_m",  "left_m", "up_m",         "sin_yaw", "cos_yaw",
      "altitude_m", "turns",  "since_turn_m", "steps"};
  return names;
}

void ProgressTracker::reset(const UavPose& start) {
  start_ = start;
  now_ = start;
  actions_.clear();
  turns_ = 0;
  sinceTurn_m_ = 0;
}

void ProgressTracker::update(sim::Action action, const UavPose& reached) {
  const bool turn = action == sim::Action::TurnLeft || action == sim::Action::TurnRight;
  if (turn) {
    if (actions_.empty() || actions_.back() != action) ++turns_;
    sinceTurn_m_ = 0;
  } else {
    const double dx = reached.position.x - now_.position.x,
                 dy = reached.position.y - now_.position.y;
    sinceTurn_m_ += std::sqrt(dx * dx + dy * dy);
  }
  actions_.push_back(action);
  now_ = reached;
}

StateVector ProgressTracker::features() const {
  const double dx = now_.position.x - start_.position.x, dy = now_.position.y - start_.position.y;
  const double c = std::cos(start_.yaw_rad), s = std::sin(start_.yaw_rad);
  const double dyaw = now_.yaw_rad - start_.yaw_rad;
  return {c * dx + s * dy, -s * dx + c * dy, now_.position.z - start_.position.z,
          std::sin(dyaw),  std::cos(dyaw),   now_.altitude_m,
          double(turns_),  sinceTurn_m_,     double(actions_.size())};
}

}  // namespace fsd::agent::fast
