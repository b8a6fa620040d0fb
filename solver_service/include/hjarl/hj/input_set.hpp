#pragma once
// Control and disturbance sets (boxes and balls) and the optimisation of a linear function over them.
// The Hamiltonian of a control-affine system only ever needs min / max of c . u over the set, and
// its argument: both have closed forms for boxes and balls.
#include <array>
#include <cmath>

#include "hjarl/hj/inline.hpp"

namespace hjarl::hj {

enum class Objective { minimize, maximize };

inline Objective opposite(Objective o) { return o == Objective::minimize ? Objective::maximize : Objective::minimize; }

template <int M>
struct InputSet {
  enum class Shape { box, ball };
  Shape shape = Shape::box;
  std::array<float, M> lo{};      // box: lower corner
  std::array<float, M> hi{};      // box: upper corner
  std::array<float, M> center{};  // ball: centre
  float radius = 0.0f;            // ball: radius (Euclidean)

  static InputSet box(std::array<float, M> lower, std::array<float, M> upper) {
    InputSet s;
    s.shape = Shape::box;
    s.lo = lower;
    s.hi = upper;
    for (int j = 0; j < M; ++j) s.center[j] = 0.5f * (lower[j] + upper[j]);
    return s;
  }
  static InputSet symmetric_box(std::array<float, M> half_width) {
    std::array<float, M> lower{};
    for (int j = 0; j < M; ++j) lower[j] = -half_width[j];
    return box(lower, half_width);
  }
  static InputSet ball(float r, std::array<float, M> c = {}) {
    InputSet s;
    s.shape = Shape::ball;
    s.radius = r;
    s.center = c;
    for (int j = 0; j < M; ++j) {
      s.lo[j] = c[j] - r;
      s.hi[j] = c[j] + r;
    }
    return s;
  }

  // Optimal value of c . u over the set. Both closed forms are evaluated and one kept: a branch on the
  // shape would keep the solver's inner loop from vectorising.
  HJARL_INLINE float optimum(const float* c, Objective o) const {
    const float sign = o == Objective::minimize ? -1.0f : 1.0f;
    float box_value = 0.0f, dot = 0.0f, norm2 = 0.0f;
    for (int j = 0; j < M; ++j) {
      box_value += c[j] * center[j] + sign * 0.5f * (hi[j] - lo[j]) * std::fabs(c[j]);
      dot += c[j] * center[j];
      norm2 += c[j] * c[j];
    }
    const float ball_value = dot + sign * radius * std::sqrt(norm2);
    return shape == Shape::box ? box_value : ball_value;
  }

  // An optimiser of c . u. Where the optimum is not unique (c_j == 0 in a box, c == 0 in a ball)
  // the centre is returned: callers that must not stall check the gradient themselves.
  void optimizer(const float* c, Objective o, float* u) const {
    const float sign = o == Objective::minimize ? -1.0f : 1.0f;
    if (shape == Shape::box) {
      for (int j = 0; j < M; ++j) {
        const float half = 0.5f * (hi[j] - lo[j]);
        u[j] = c[j] == 0.0f ? center[j] : center[j] + sign * half * (c[j] > 0.0f ? 1.0f : -1.0f);
      }
      return;
    }
    float norm2 = 0.0f;
    for (int j = 0; j < M; ++j) norm2 += c[j] * c[j];
    const float scale = norm2 > 0.0f ? sign * radius / std::sqrt(norm2) : 0.0f;
    for (int j = 0; j < M; ++j) u[j] = center[j] + scale * c[j];
  }

  // Largest |sum_j a_j (u_j - center_j)| over the set: the spread of a row of a Jacobian times the input.
  HJARL_INLINE float spread(const float* a) const {
    float box_value = 0.0f, norm2 = 0.0f;
    for (int j = 0; j < M; ++j) {
      box_value += 0.5f * (hi[j] - lo[j]) * std::fabs(a[j]);
      norm2 += a[j] * a[j];
    }
    const float ball_value = radius * std::sqrt(norm2);
    return shape == Shape::box ? box_value : ball_value;
  }
};

}  // namespace hjarl::hj
