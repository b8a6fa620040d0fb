#pragma once
// Velocity commands as a TurtleBot3 Burger executes them.
//
// The Burger's firmware (OpenCR) limits |linear.x| to 0.22 m/s and |angular.z| to 2.84 rad/s, and its
// commands travel with a resolution of 0.01 (m/s, rad/s). The bridge clamps to the configured limits (never
// above the hardware's) and quantises itself, so that what it logs is what the robot drives; the simulated
// robot applies the same two rules to whatever it receives.
#include <cmath>
#include <stdexcept>
#include <string>

namespace hjarl::bridge {

inline constexpr double kBurgerMaxLinear = 0.22;   // m/s
inline constexpr double kBurgerMaxAngular = 2.84;  // rad/s
inline constexpr double kCommandResolution = 0.01;

struct Command {
  double linear = 0.0;   // m/s, forward (geometry_msgs/Twist linear.x)
  double angular = 0.0;  // rad/s, counter-clockwise (angular.z)
  bool is_zero() const { return linear == 0.0 && angular == 0.0; }
  bool operator==(const Command&) const = default;
};

struct CommandLimits {
  double max_linear = kBurgerMaxLinear;
  double max_angular = 1.0;  // the lowered turn rate of the real runs (REFERENCE.md 2)

  // Throws std::invalid_argument naming the value when a limit is not positive or above the hardware's.
  void validate() const;
};

// Nearest multiple of `resolution`, ties away from zero (std::round), then pulled inside [-limit, limit] onto
// the largest multiple not above it: quantising never exceeds a limit that is not itself a multiple.
// NaN gives 0: a command that is not a number must never move a robot.
double quantise(double value, double limit, double resolution = kCommandResolution);

// Clamps both components to `limits` (and the hardware's), then quantises them. NaN components become 0.
Command clamp_and_quantise(const Command& c, const CommandLimits& limits);

}  // namespace hjarl::bridge
