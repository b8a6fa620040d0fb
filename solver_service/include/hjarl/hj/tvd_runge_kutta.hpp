#pragma once
// Total-variation-diminishing Runge-Kutta schemes of Shu & Osher as convex combinations of Euler steps:
// stage s computes  V_s = a_s V_0 + (1 - a_s) (V_{s-1} + dt L(V_{s-1})).
#include <array>

namespace hjarl::hj {

enum class TimeIntegrator { rk1, rk2, rk3 };

struct TvdRkTableau {
  int stages;
  std::array<float, 3> weight_of_initial;  // a_s
};

inline TvdRkTableau tableau(TimeIntegrator t) {
  switch (t) {
    case TimeIntegrator::rk1: return {1, {0.0f, 0.0f, 0.0f}};
    case TimeIntegrator::rk2: return {2, {0.0f, 0.5f, 0.0f}};
    case TimeIntegrator::rk3: return {3, {0.0f, 0.75f, 1.0f / 3.0f}};
  }
  return {1, {0.0f, 0.0f, 0.0f}};
}

}  // namespace hjarl::hj
