#pragma once
// Implicit surface functions for targets and avoid sets (negative inside).
#include <algorithm>
#include <cmath>
#include <vector>

namespace hjarl::hj {

struct Rectangle {
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
};

// Euclidean signed distance to an axis-aligned rectangle.
inline double signed_distance(const Rectangle& r, double x, double y) {
  const double dx = std::max(r.x_min - x, x - r.x_max);
  const double dy = std::max(r.y_min - y, y - r.y_max);
  if (dx <= 0 && dy <= 0) return std::max(dx, dy);
  return std::hypot(std::max(dx, 0.0), std::max(dy, 0.0));
}

// Signed distance to a union of rectangles.
inline double signed_distance(const std::vector<Rectangle>& rs, double x, double y) {
  double d = INFINITY;
  for (const auto& r : rs) d = std::min(d, signed_distance(r, x, y));
  return d;
}

// max_i of the per-dimension distance outside [lo_i, hi_i]: a box's level function (hj_reachability's rectangle).
inline double box_function(const double* x, const double* lo, const double* hi, int n) {
  double v = -INFINITY;
  for (int i = 0; i < n; ++i) v = std::max(v, std::max(lo[i] - x[i], x[i] - hi[i]));
  return v;
}

}  // namespace hjarl::hj
