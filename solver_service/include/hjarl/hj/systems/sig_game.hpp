#pragma once
// The one-vs-one reach-avoid game with single integrators (REFERENCE.md section 1).
// sig_1v1: state (xA, yA, xD, yD); the attacker's velocity is the control (it minimises: V < 0 means the
// attacker wins), the defender's velocity the disturbance (it maximises).
// Target (attacker wins): attacker inside a destination and not captured; avoid: captured.
// sig_1v0: the attacker alone, state (xA, yA), reaching a destination.
#include <algorithm>
#include <cmath>
#include <vector>

#include "hjarl/hj/input_set.hpp"
#include "hjarl/hj/systems/shapes.hpp"

namespace hjarl::hj {

struct SigGameParams {
  double attacker_speed = 1.0;
  double defender_speed = 1.5;
  double capture_radius = 0.1;
  std::vector<Rectangle> destinations{{0.6, 0.8, 0.1, 0.3}};
  bool defender_box = false;  // true: velocity in a box of half-width defender_speed (the authors' clipping)
};

struct Sig1v1 {
  static constexpr int kStateDim = 4, kControlDim = 2, kDisturbanceDim = 2;
  SigGameParams params;
  InputSet<2> control_set;
  InputSet<2> disturbance_set;
  Objective control_objective = Objective::minimize;

  explicit Sig1v1(const SigGameParams& p) : params(p) {
    control_set = InputSet<2>::ball(static_cast<float>(p.attacker_speed));
    const auto vd = static_cast<float>(p.defender_speed);
    disturbance_set = p.defender_box ? InputSet<2>::symmetric_box({vd, vd}) : InputSet<2>::ball(vd);
  }

  HJARL_INLINE void dynamics(const float*, float* f, float* G, float* D) const {
    for (int i = 0; i < 4; ++i) f[i] = 0.0f;
    for (int k = 0; k < 8; ++k) G[k] = D[k] = 0.0f;
    G[0 * 2 + 0] = 1.0f;
    G[1 * 2 + 1] = 1.0f;
    D[2 * 2 + 0] = 1.0f;
    D[3 * 2 + 1] = 1.0f;
  }
  // Closed forms: the input Jacobians are identity blocks, so H is each player's set optimised against its
  // own half of the gradient, H = min_{u in U} p_A . u + max_{d in D} p_D . d, and alpha = (vA, vA, vD, vD).
  HJARL_INLINE float hamiltonian(const float*, const float* p) const {
    return control_set.optimum(p, Objective::minimize) + disturbance_set.optimum(p + 2, Objective::maximize);
  }
  HJARL_INLINE void dissipation_bounds(const float*, float* alpha) const {
    alpha[0] = alpha[1] = static_cast<float>(params.attacker_speed);
    alpha[2] = alpha[3] = static_cast<float>(params.defender_speed);
  }
  double capture_margin(const double* x) const {  // > 0 inside the capture disc
    return params.capture_radius - std::hypot(x[0] - x[2], x[1] - x[3]);
  }
  double target(const double* x) const {
    return std::max(signed_distance(params.destinations, x[0], x[1]), capture_margin(x));
  }
  double avoid(const double* x) const { return capture_margin(x); }
};

struct Sig1v0 {
  static constexpr int kStateDim = 2, kControlDim = 2, kDisturbanceDim = 0;
  SigGameParams params;
  InputSet<2> control_set;
  InputSet<0> disturbance_set;
  Objective control_objective = Objective::minimize;

  explicit Sig1v0(const SigGameParams& p) : params(p) {
    control_set = InputSet<2>::ball(static_cast<float>(p.attacker_speed));
  }
  HJARL_INLINE void dynamics(const float*, float* f, float* G, float*) const {
    f[0] = f[1] = 0.0f;
    G[0] = 1.0f;
    G[1] = 0.0f;
    G[2] = 0.0f;
    G[3] = 1.0f;
  }
  double target(const double* x) const { return signed_distance(params.destinations, x[0], x[1]); }
};

}  // namespace hjarl::hj
