#pragma once
// x' = a u, |u| <= 1 (a ball): every direction at speed a. Target |x - c| <= r.
// Reach (control minimises): V(x, tau) = max(|x - c| - a tau, 0) - r, the test problem with a closed form.
#include <array>
#include <cmath>

#include "hjarl/hj/input_set.hpp"

namespace hjarl::hj {

template <int N>
struct Isotropic {
  static constexpr int kStateDim = N, kControlDim = N, kDisturbanceDim = 0;
  double speed = 1.0;
  double radius = 0.5;
  std::array<double, N> center{};
  InputSet<N> control_set;
  InputSet<0> disturbance_set;
  Objective control_objective = Objective::minimize;

  Isotropic(double a, double r) : speed(a), radius(r), control_set(InputSet<N>::ball(static_cast<float>(a))) {}

  HJARL_INLINE void dynamics(const float*, float* f, float* G, float*) const {
    for (int i = 0; i < N; ++i) {
      f[i] = 0.0f;
      for (int j = 0; j < N; ++j) G[i * N + j] = i == j ? 1.0f : 0.0f;
    }
  }
  double target(const double* x) const {
    double s = 0;
    for (int i = 0; i < N; ++i) s += (x[i] - center[i]) * (x[i] - center[i]);
    return std::sqrt(s) - radius;
  }
};

}  // namespace hjarl::hj
