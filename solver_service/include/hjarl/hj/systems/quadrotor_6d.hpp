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

  explicit Quadrotor6d(const QuadrotorParams& p) : params(p) {
    std::array<float, 3> u{}, d{};
    for (int i = 0; i < 3; ++i) {
      u[i] = static_cast<float>(p.torque_bound[i]);
      d[i] = static_cast<float>(p.level * p.torque_bound[i]);
    }
    control_set = InputSet<3>::symmetric_box(u);
    disturbance_set = InputSet<3>::symmetric_box(d);
  }

  void dynamics(const float* x, float* f, float* G, float* D) const {
    const float phi = x[0], theta = x[1], p = x[3], q = x[4], r = x[5];
    const float sphi = std::sin(phi), cphi = std::cos(phi), ctheta = std::cos(theta), ttheta = std::tan(theta);
    const auto ixx = static_cast<float>(params.ixx), iyy = static_cast<float>(params.iyy),
               izz = static_cast<float>(params.izz);
    f[0] = p + sphi * ttheta * q + cphi * ttheta * r;
    f[1] = cphi * q - sphi * r;
    f[2] = (sphi * q + cphi * r) / ctheta;
    f[3] = (iyy - izz) * q * r / ixx;
    f[4] = (izz - ixx) * p * r / iyy;
    f[5] = (ixx - iyy) * p * q / izz;
    for (int k = 0; k < 18; ++k) G[k] = 0.0f;
    G[3 * 3 + 0] = 1.0f / ixx;
    G[4 * 3 + 1] = 1.0f / iyy;
    G[5 * 3 + 2] = 1.0f / izz;
    for (int k = 0; k < 18; ++k) D[k] = G[k];
  }
  double target(const double* x) const {
    return x[0] * x[0] + x[1] * x[1] + x[3] * x[3] + x[4] * x[4] + x[5] * x[5];
  }
};

}  // namespace hjarl::hj
