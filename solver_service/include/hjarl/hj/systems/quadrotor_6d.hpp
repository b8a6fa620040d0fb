#pragma once
// The nominal attitude model of the quadrotor (REFERENCE.md section 3), state (phi, theta, psi, p, q, r):
//   phi'   = p + sin(phi) tan(theta) q + cos(phi) tan(theta) r
//   theta' = cos(phi) q - sin(phi) r
//   psi'   = (sin(phi) q + cos(phi) r) / cos(theta)
//   p' = ((Iyy - Izz) q r + tau_x + d_x) / Ixx,  q' = ((Izz - Ixx) p r + tau_y + d_y) / Iyy,
//   r' = ((Ixx - Iyy) p q + tau_z + d_z) / Izz
// Torque control in a box (it minimises), disturbance box = level x the control bound (it maximises),
// cost l = phi^2 + theta^2 + p^2 + q^2 + r^2, value = max of l over the horizon.
#include <array>
#include <cmath>

#include "hjarl/hj/fast_trig.hpp"
#include "hjarl/hj/input_set.hpp"

namespace hjarl::hj {

struct QuadrotorParams {
  // The simulator's inertias (not the 1.65e-5 / 2.92e-5 of the authors' HJ model: REFERENCE.md fix).
  double ixx = 1.4e-5, iyy = 1.4e-5, izz = 2.17e-5;
  std::array<double, 3> torque_bound{5.3e-3, 5.3e-3, 1.43e-4};
  double level = 0.0;
};

struct Quadrotor6d {
  static constexpr int kStateDim = 6, kControlDim = 3, kDisturbanceDim = 3;
  QuadrotorParams params;
  InputSet<3> control_set;
  InputSet<3> disturbance_set;
  Objective control_objective = Objective::minimize;

  // Float copies of the parameters the inner loop reads (double -> float conversions there stop it vectorising).
  float inertia[3] = {};
  float inverse_inertia_[3] = {};

  explicit Quadrotor6d(const QuadrotorParams& p) : params(p) {
    inertia[0] = static_cast<float>(p.ixx);
    inertia[1] = static_cast<float>(p.iyy);
    inertia[2] = static_cast<float>(p.izz);
    for (int i = 0; i < 3; ++i) inverse_inertia_[i] = 1.0f / inertia[i];
    std::array<float, 3> u{}, d{};
    for (int i = 0; i < 3; ++i) {
      u[i] = static_cast<float>(p.torque_bound[i]);
      d[i] = static_cast<float>(p.level * p.torque_bound[i]);
    }
    control_set = InputSet<3>::symmetric_box(u);
    disturbance_set = InputSet<3>::symmetric_box(d);
  }

  // The drift alone: the closed forms below need no Jacobian arrays (whose zero-filling GCC turns into a
  // memset call that stops the solver's loop from vectorising).
  HJARL_INLINE void drift(const float* x, float* f) const {
    const float phi = x[0], theta = x[1], p = x[3], q = x[4], r = x[5];
    float sphi, cphi, stheta, ctheta;
    fast_sincos(phi, sphi, cphi);
    fast_sincos(theta, stheta, ctheta);
    const float ttheta = stheta / ctheta;
    const float ixx = inertia[0], iyy = inertia[1], izz = inertia[2];
    f[0] = p + sphi * ttheta * q + cphi * ttheta * r;
    f[1] = cphi * q - sphi * r;
    f[2] = (sphi * q + cphi * r) / ctheta;
    f[3] = (iyy - izz) * q * r / ixx;
    f[4] = (izz - ixx) * p * r / iyy;
    f[5] = (ixx - iyy) * p * q / izz;
  }
  // 1 / I_i: the input Jacobians' only non-zero entries, on the rates' rows.
  HJARL_INLINE float inverse_inertia(int i) const { return inverse_inertia_[i]; }
  HJARL_INLINE void dynamics(const float* x, float* f, float* G, float* D) const {
    drift(x, f);
    for (int k = 0; k < 18; ++k) G[k] = 0.0f;
    for (int i = 0; i < 3; ++i) G[(3 + i) * 3 + i] = inverse_inertia(i);
    for (int k = 0; k < 18; ++k) D[k] = G[k];
  }
  double target(const double* x) const {
    return x[0] * x[0] + x[1] * x[1] + x[3] * x[3] + x[4] * x[4] + x[5] * x[5];
  }

  // The Lax-Friedrichs bound need only dominate |dH/dp_i| (the Hamiltonian's Lipschitz constant), not every
  // velocity: the control and the disturbance push the same torque channel, so on rate i they net out to
  //   H = p . f(x) + sum_i (dmax_i - umax_i) / I_i |p_rate_i|,  dH/dp_rate_i = f_i + (dmax_i - umax_i) / I_i sign(p_i),
  // and alpha_rate_i = |f_i| + |dmax_i - umax_i| / I_i. The velocity bound |f_i| + (umax_i + dmax_i) / I_i smears
  // more and sets a CFL step (1 + level) / |1 - level| times shorter: at level 1 the torques cancel exactly.
  HJARL_INLINE void dissipation_bounds(const float* x, float* alpha) const {
    float f[6];
    drift(x, f);
    for (int i = 0; i < 3; ++i) alpha[i] = std::fabs(f[i]);
    for (int i = 0; i < 3; ++i)
      alpha[3 + i] = std::fabs(f[3 + i]) + std::fabs(disturbance_set.hi[i] - control_set.hi[i]) * inverse_inertia(i);
  }
};

// The same model without the yaw angle: psi appears in no equation but its own and not in l, so the
// 6D value is constant along psi and equals this 5D value at (phi, theta, p, q, r). quadrotor_6d solves
// this one and broadcasts it along psi: 15x fewer nodes on a 15^6 grid, the same numbers.
struct Quadrotor5d {
  static constexpr int kStateDim = 5, kControlDim = 3, kDisturbanceDim = 3;
  Quadrotor6d full;
  InputSet<3> control_set;
  InputSet<3> disturbance_set;
  Objective control_objective = Objective::minimize;

  explicit Quadrotor5d(const QuadrotorParams& p)
      : full(p), control_set(full.control_set), disturbance_set(full.disturbance_set) {}

  // (phi, theta, p, q, r) -> the full state at psi = 0, and a full per-dimension array -> psi's entry dropped.
  HJARL_INLINE static void with_psi(const float* x, float* x6) {
    x6[0] = x[0];
    x6[1] = x[1];
    x6[2] = 0.0f;
    for (int i = 2; i < 5; ++i) x6[i + 1] = x[i];
  }
  HJARL_INLINE static void without_psi(const float* v6, float* v) {
    v[0] = v6[0];
    v[1] = v6[1];
    for (int i = 2; i < 5; ++i) v[i] = v6[i + 1];
  }
  HJARL_INLINE void drift(const float* x, float* f) const {
    float x6[6], f6[6];
    with_psi(x, x6);
    full.drift(x6, f6);
    without_psi(f6, f);
  }
  HJARL_INLINE void dynamics(const float* x, float* f, float* G, float* D) const {
    drift(x, f);
    for (int k = 0; k < 15; ++k) G[k] = 0.0f;
    for (int i = 0; i < 3; ++i) G[(2 + i) * 3 + i] = full.inverse_inertia(i);
    for (int k = 0; k < 15; ++k) D[k] = G[k];
  }
  double target(const double* x) const { return x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3] + x[4] * x[4]; }

  // Closed forms (the input Jacobians are constant and diagonal on the rates), those of the full model:
  //   H = p . f(x) + sum_i (dmax_i - umax_i) / I_i |p_rate_i|,  alpha_rate_i = |f_i| + |dmax_i - umax_i| / I_i.
  HJARL_INLINE float hamiltonian(const float* x, const float* p) const {
    float f[5];
    drift(x, f);
    float h = 0.0f;
    for (int i = 0; i < 5; ++i) h += p[i] * f[i];
    for (int i = 0; i < 3; ++i)
      h += (disturbance_set.hi[i] - control_set.hi[i]) * full.inverse_inertia(i) * std::fabs(p[2 + i]);
    return h;
  }
  HJARL_INLINE void dissipation_bounds(const float* x, float* alpha) const {
    float x6[6], alpha6[6];
    with_psi(x, x6);
    full.dissipation_bounds(x6, alpha6);
    without_psi(alpha6, alpha);
  }
};

}  // namespace hjarl::hj
