#pragma once
// Ghost values beyond the edge of a non-periodic dimension (periodic dimensions wrap instead).
//
// constant: the ghost repeats the edge value (zero normal derivative). Robust and monotone; the choice for
// max_over_time problems, where a maximising input pushing out of the grid would otherwise feed on
// ever-growing extrapolated ghosts (the quadrotor's value grew without bound under the rule below).
//
// extrapolate_away_from_zero:
// Outside the set (edge value >= 0) the ghost continues the edge value with the edge slope's magnitude,
// moving away from the zero level: a reachable set never leaks in through the boundary
// (hj_reachability's "extrapolate away from zero").
// Inside the set (edge value < 0) the ghost repeats the edge value. Extrapolating there too would put
// ghosts below the edge wherever a kink of max(l, g) meets the boundary (the edge on a plateau, its
// neighbour rising): a minimising control then drags the edge below the plateau, the avoid projection
// rebuilds the kink every step, and the error spreads over the whole plateau (tests/hj/
// test_solver_analytic.cpp, ReachAvoidValueStays...). Values inside the set only ever fall towards the
// target's minimum, so a flat ghost loses nothing there.
#include <cmath>

namespace hjarl::hj {

enum class BoundaryCondition { extrapolate_away_from_zero, constant };

// Ghost value k >= 1 cells outside an edge whose value is `edge` and whose inner neighbour is `inner`.
inline float extrapolate_away_from_zero(float edge, float inner, int k) {
  const float slope = std::fabs(edge - inner);
  return edge < 0.0f ? edge : edge + slope * static_cast<float>(k);
}

inline float ghost_value(BoundaryCondition bc, float edge, float inner, int k) {
  return bc == BoundaryCondition::constant ? edge : extrapolate_away_from_zero(edge, inner, k);
}

}  // namespace hjarl::hj
