#include "hjarl/bridge/commands.hpp"

#include <algorithm>

#include "hjarl/bridge/unicycle.hpp"

namespace hjarl::bridge {

void CommandLimits::validate() const {
  if (!(max_linear > 0.0 && max_linear <= kBurgerMaxLinear))
    throw std::invalid_argument("max linear speed " + std::to_string(max_linear) + " m/s must be in (0, " +
                                std::to_string(kBurgerMaxLinear) + "] (the Burger's limit)");
  if (!(max_angular > 0.0 && max_angular <= kBurgerMaxAngular))
    throw std::invalid_argument("turn rate " + std::to_string(max_angular) + " rad/s must be in (0, " +
                                std::to_string(kBurgerMaxAngular) + "] (the Burger's limit)");
}

double quantise(double value, double limit, double resolution) {
  if (!std::isfinite(value)) return 0.0;
  const double steps_max = std::floor(limit / resolution + 1e-9);  // largest multiple not above the limit
  double steps = std::round(value / resolution);
  steps = std::clamp(steps, -steps_max, steps_max);
  // steps * resolution is the nearest double to the multiple (0.01 itself is not representable).
  return steps == 0.0 ? 0.0 : steps * resolution;
}

Command clamp_and_quantise(const Command& c, const CommandLimits& limits) {
  const double lin = std::min(limits.max_linear, kBurgerMaxLinear);
  const double ang = std::min(limits.max_angular, kBurgerMaxAngular);
  return {quantise(c.linear, lin), quantise(c.angular, ang)};
}

void UnicycleRobot::command(const Command& received) {
  applied_ = clamp_and_quantise(received, CommandLimits{kBurgerMaxLinear, kBurgerMaxAngular});
}

void UnicycleRobot::step(double dt) {
  const double v = applied_.linear, w = applied_.angular;
  const double th = pose_.yaw, th1 = th + w * dt;
  // Below |w dt| ~ 1e-9 the arc formula loses its digits to cancellation; the straight segment is then exact
  // to double precision (the arc deviates from it by v w dt^2 / 2).
  if (std::fabs(w * dt) < 1e-9) {
    pose_.x += v * dt * std::cos(th);
    pose_.y += v * dt * std::sin(th);
  } else {
    pose_.x += v / w * (std::sin(th1) - std::sin(th));
    pose_.y -= v / w * (std::cos(th1) - std::cos(th));
  }
  pose_.yaw = wrap_angle(th1);
}

}  // namespace hjarl::bridge
