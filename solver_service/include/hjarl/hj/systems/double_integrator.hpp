#pragma once
// x1' = x2, x2' = u, |u| <= umax: the minimum-time-to-origin problem with a closed-form switching surface.
#include <cmath>

#include "hjarl/hj/input_set.hpp"

namespace hjarl::hj {

struct DoubleIntegrator {
  static constexpr int kStateDim = 2, kControlDim = 1, kDisturbanceDim = 0;
  double max_acceleration = 1.0;
  double radius = 0.05;  // target: the ball |x| <= radius around the origin
  InputSet<1> control_set;
  InputSet<0> disturbance_set;
  Objective control_objective = Objective::minimize;

  DoubleIntegrator(double umax, double r)
      : max_acceleration(umax), radius(r), control_set(InputSet<1>::symmetric_box({static_cast<float>(umax)})) {}

  HJARL_INLINE void dynamics(const float* x, float* f, float* G, float*) const {
    f[0] = x[1];
    f[1] = 0.0f;
    G[0] = 0.0f;
    G[1] = 1.0f;
  }
  double target(const double* x) const { return std::hypot(x[0], x[1]) - radius; }

  // Minimum time to the origin with bang-bang control (Bryson & Ho), for umax = 1 scaled by umax.
  static double minimum_time(double x1, double x2, double umax = 1.0) {
    const double a = umax;
    if (x1 > -x2 * std::fabs(x2) / (2 * a)) return x2 / a + 2 * std::sqrt(x1 / a + x2 * x2 / (2 * a * a));
    return -x2 / a + 2 * std::sqrt(-x1 / a + x2 * x2 / (2 * a * a));
  }
};

}  // namespace hjarl::hj
