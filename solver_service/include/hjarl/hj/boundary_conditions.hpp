#pragma once
// Ghost values beyond the edge of a non-periodic dimension (periodic dimensions wrap instead).
// Extrapolation away from zero continues the edge value with the edge slope's magnitude, moving
// away from the zero level: it never creates a spurious zero level outside the grid, which is
// what keeps a reachable set from leaking in through the boundary (hj_reachability's default).
#include <cmath>

namespace hjarl::hj {

// Ghost value k >= 1 cells outside an edge whose value is `edge` and whose inner neighbour is `inner`.
inline float extrapolate_away_from_zero(float edge, float inner, int k) {
  const float slope = std::fabs(edge - inner);
  return edge + (edge >= 0.0f ? 1.0f : -1.0f) * slope * static_cast<float>(k);
}

}  // namespace hjarl::hj
