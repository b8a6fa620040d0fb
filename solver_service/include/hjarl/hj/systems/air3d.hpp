#pragma once
// The classic 3D aircraft collision avoidance (Mitchell, Bayen & Tomlin 2005; ToolboxLS, hj_reachability):
// relative state (x, y, psi) of the pursuer in the evader's frame,
//   x' = -va + vb cos(psi) + a y,  y' = vb sin(psi) - a x,  psi' = b - a,
// evader turn a = control (maximises: it avoids), pursuer turn b = disturbance (minimises).
// Target: the collision cylinder x^2 + y^2 <= R^2.
#include <cmath>

#include "hjarl/hj/fast_trig.hpp"
#include "hjarl/hj/input_set.hpp"

namespace hjarl::hj {

struct Air3dParams {
  double evader_speed = 5.0, pursuer_speed = 5.0;
  double evader_max_turn = 1.0, pursuer_max_turn = 1.0;
  double collision_radius = 5.0;
};

struct Air3d {
  static constexpr int kStateDim = 3, kControlDim = 1, kDisturbanceDim = 1;
  Air3dParams params;
  InputSet<1> control_set;
  InputSet<1> disturbance_set;
  Objective control_objective = Objective::maximize;

  explicit Air3d(const Air3dParams& p)
      : params(p),
        control_set(InputSet<1>::symmetric_box({static_cast<float>(p.evader_max_turn)})),
        disturbance_set(InputSet<1>::symmetric_box({static_cast<float>(p.pursuer_max_turn)})) {}
  HJARL_INLINE void dynamics(const float* x, float* f, float* G, float* D) const {
    const auto va = static_cast<float>(params.evader_speed), vb = static_cast<float>(params.pursuer_speed);
    float s, c;
    fast_sincos(x[2], s, c);
    f[0] = -va + vb * c;
    f[1] = vb * s;
    f[2] = 0.0f;
    G[0] = x[1];
    G[1] = -x[0];
    G[2] = -1.0f;
    D[0] = 0.0f;
    D[1] = 0.0f;
    D[2] = 1.0f;
  }
  double target(const double* x) const { return std::hypot(x[0], x[1]) - params.collision_radius; }
};

}  // namespace hjarl::hj
