#pragma once
// A 4D plane (hj_reachability's benchmark): x' = v cos th, y' = v sin th, th' = w, v' = a,
// control (w, a) in [-1, 1] x [0.5, 1] (it minimises: reach). Target: a box around (0, 0, pi, 9).
#include <array>
#include <cmath>

#include "hjarl/hj/fast_trig.hpp"
#include "hjarl/hj/input_set.hpp"
#include "hjarl/hj/systems/shapes.hpp"

namespace hjarl::hj {

struct Plane4dParams {
  double max_turn = 1.0;
  double min_acceleration = 0.5, max_acceleration = 1.0;
  std::array<double, 4> target_center{0.0, 0.0, M_PI, 9.0};
  std::array<double, 4> target_width{2.0, 2.0, M_PI / 2, 1.0};
};

struct Plane4d {
  static constexpr int kStateDim = 4, kControlDim = 2, kDisturbanceDim = 0;
  Plane4dParams params;
  InputSet<2> control_set;
  InputSet<0> disturbance_set;
  Objective control_objective = Objective::minimize;

  explicit Plane4d(const Plane4dParams& p)
      : params(p),
        control_set(InputSet<2>::box({static_cast<float>(-p.max_turn), static_cast<float>(p.min_acceleration)},
                                     {static_cast<float>(p.max_turn), static_cast<float>(p.max_acceleration)})) {}
  HJARL_INLINE void dynamics(const float* x, float* f, float* G, float*) const {
    float s, c;
    fast_sincos(x[2], s, c);
    f[0] = x[3] * c;
    f[1] = x[3] * s;
    f[2] = 0.0f;
    f[3] = 0.0f;
    for (int k = 0; k < 8; ++k) G[k] = 0.0f;
    G[2 * 2 + 0] = 1.0f;
    G[3 * 2 + 1] = 1.0f;
  }
  double target(const double* x) const {
    double lo[4], hi[4];
    for (int i = 0; i < 4; ++i) {
      lo[i] = params.target_center[i] - 0.5 * params.target_width[i];
      hi[i] = params.target_center[i] + 0.5 * params.target_width[i];
    }
    return box_function(x, lo, hi, 4);
  }
};

}  // namespace hjarl::hj
