#pragma once
// The reach-avoid game with Dubins cars (TurtleBot3 Burgers, REFERENCE.md section 2).
// dubins_1v0: (x, y, theta) of the attacker; x' = v cos th, y' = v sin th, th' = u, |u| <= w_max; reach a destination.
// dubins_1v1: (xA, yA, thA, xD, yD, thD); attacker turn rate = control (minimises), defender's = disturbance.
#include <algorithm>
#include <cmath>
#include <vector>

#include "hjarl/hj/fast_trig.hpp"
#include "hjarl/hj/input_set.hpp"
#include "hjarl/hj/systems/shapes.hpp"

namespace hjarl::hj {

struct DubinsGameParams {
  double speed = 0.22;            // both players, m/s
  double attacker_max_turn = 1.0;  // rad/s
  double defender_max_turn = 1.0;
  double capture_radius = 0.30;   // on xy
  std::vector<Rectangle> destinations{{0.6, 0.8, 0.1, 0.3}};
};

struct Dubins1v0 {
  static constexpr int kStateDim = 3, kControlDim = 1, kDisturbanceDim = 0;
  DubinsGameParams params;
  InputSet<1> control_set;
  InputSet<0> disturbance_set;
  Objective control_objective = Objective::minimize;

  explicit Dubins1v0(const DubinsGameParams& p)
      : params(p), control_set(InputSet<1>::symmetric_box({static_cast<float>(p.attacker_max_turn)})) {}
  HJARL_INLINE void dynamics(const float* x, float* f, float* G, float*) const {
    const float v = static_cast<float>(params.speed);
    float s, c;
    fast_sincos(x[2], s, c);
    f[0] = v * c;
    f[1] = v * s;
    f[2] = 0.0f;
    G[0] = 0.0f;
    G[1] = 0.0f;
    G[2] = 1.0f;
  }
  double target(const double* x) const { return signed_distance(params.destinations, x[0], x[1]); }
};

struct Dubins1v1 {
  static constexpr int kStateDim = 6, kControlDim = 1, kDisturbanceDim = 1;
  DubinsGameParams params;
  InputSet<1> control_set;
  InputSet<1> disturbance_set;
  Objective control_objective = Objective::minimize;

  explicit Dubins1v1(const DubinsGameParams& p)
      : params(p),
        control_set(InputSet<1>::symmetric_box({static_cast<float>(p.attacker_max_turn)})),
        disturbance_set(InputSet<1>::symmetric_box({static_cast<float>(p.defender_max_turn)})) {}
  HJARL_INLINE void dynamics(const float* x, float* f, float* G, float* D) const {
    const float v = static_cast<float>(params.speed);
    float sa, ca, sd, cd;
    fast_sincos(x[2], sa, ca);
    fast_sincos(x[5], sd, cd);
    f[0] = v * ca;
    f[1] = v * sa;
    f[2] = 0.0f;
    f[3] = v * cd;
    f[4] = v * sd;
    f[5] = 0.0f;
    for (int i = 0; i < 6; ++i) G[i] = D[i] = 0.0f;
    G[2] = 1.0f;
    D[5] = 1.0f;
  }
  double capture_margin(const double* x) const {
    return params.capture_radius - std::hypot(x[0] - x[3], x[1] - x[4]);
  }
  double target(const double* x) const {
    return std::max(signed_distance(params.destinations, x[0], x[1]), capture_margin(x));
  }
  double avoid(const double* x) const { return capture_margin(x); }
};

}  // namespace hjarl::hj
