#pragma once
// Ghost values beyond the edge of a non-periodic dimension (periodic dimensions wrap instead).
//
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

// Ghost value k >= 1 cells outside an edge whose value is `edge` and whose inner neighbour is `inner`.
inline float extrapolate_away_from_zero(float edge, float inner, int k) {
  const float slope = std::fabs(edge - inner);
  return edge < 0.0f ? edge : edge + slope * static_cast<float>(k);
}

}  // namespace hjarl::hj
