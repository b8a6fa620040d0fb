#pragma once
// One-sided (upwind) approximations of a spatial derivative from a 1D stencil.
// Each scheme takes the stencil values v[-kGhost .. kGhost] around the node as scalar arguments (so it
// inlines into vector loops) and writes the left-biased derivative D- and the right-biased derivative D+ (Osher & Fedkiw, "Level Set Methods",
// ch. 3: first order upwind, ENO2 with the smaller second difference, WENO5 of Jiang & Peng).
#include <algorithm>
#include <cmath>

#include "hjarl/hj/inline.hpp"

namespace hjarl::hj {

enum class SpatialScheme { upwind1, eno2, weno5 };

struct Upwind1 {
  static constexpr int kGhost = 1;
  HJARL_INLINE static void from_values(float v_1, float v0, float v1, float inv_dx, float& dm, float& dp) {
    dm = (v0 - v_1) * inv_dx;
    dp = (v1 - v0) * inv_dx;
  }
};

struct Eno2 {
  static constexpr int kGhost = 2;
  // The smaller-in-magnitude of two second differences (ENO's smoothest-stencil choice).
  HJARL_INLINE static float smaller(float a, float b) { return std::fabs(a) <= std::fabs(b) ? a : b; }
  HJARL_INLINE static void from_values(float v_2, float v_1, float v0, float v1, float v2, float inv_dx, float& dm,
                                 float& dp) {
    const float d2m = v0 - 2.0f * v_1 + v_2;  // second differences (times dx^2) at i-1, i, i+1
    const float d2c = v1 - 2.0f * v0 + v_1;
    const float d2p = v2 - 2.0f * v1 + v0;
    dm = (v0 - v_1 + 0.5f * smaller(d2m, d2c)) * inv_dx;
    dp = (v1 - v0 - 0.5f * smaller(d2c, d2p)) * inv_dx;
  }
};

struct Weno5 {
  static constexpr int kGhost = 3;
  // Combines the three third-order ENO candidates from the five one-sided differences a..e.
  HJARL_INLINE static float combine(float a, float b, float c, float d, float e) {
    const float p1 = a / 3.0f - 7.0f * b / 6.0f + 11.0f * c / 6.0f;
    const float p2 = -b / 6.0f + 5.0f * c / 6.0f + d / 3.0f;
    const float p3 = c / 3.0f + 5.0f * d / 6.0f - e / 6.0f;
    const float s1 = 13.0f / 12.0f * (a - 2 * b + c) * (a - 2 * b + c) + 0.25f * (a - 4 * b + 3 * c) * (a - 4 * b + 3 * c);
    const float s2 = 13.0f / 12.0f * (b - 2 * c + d) * (b - 2 * c + d) + 0.25f * (b - d) * (b - d);
    const float s3 = 13.0f / 12.0f * (c - 2 * d + e) * (c - 2 * d + e) + 0.25f * (3 * c - 4 * d + e) * (3 * c - 4 * d + e);
    // Osher & Fedkiw's scale-aware epsilon keeps the weights meaningful for tiny gradients; its floor
    // keeps 1 / (s + eps)^2 finite in float where the value is flat (all differences zero).
    const float eps = 1e-6f * std::max(std::max(std::max(a * a, b * b), std::max(c * c, d * d)), e * e) + 1e-12f;
    const float a1 = 0.1f / ((s1 + eps) * (s1 + eps));
    const float a2 = 0.6f / ((s2 + eps) * (s2 + eps));
    const float a3 = 0.3f / ((s3 + eps) * (s3 + eps));
    return (a1 * p1 + a2 * p2 + a3 * p3) / (a1 + a2 + a3);
  }
  HJARL_INLINE static void from_values(float v_3, float v_2, float v_1, float v0, float v1, float v2, float v3,
                                 float inv_dx, float& dm, float& dp) {
    const float d_3 = v_2 - v_3, d_2 = v_1 - v_2, d_1 = v0 - v_1;
    const float d0 = v1 - v0, d1 = v2 - v1, d2 = v3 - v2;
    dm = combine(d_3, d_2, d_1, d0, d1) * inv_dx;
    dp = combine(d2, d1, d0, d_1, d_2) * inv_dx;
  }
};

// D- and D+ along a whole line: rows[k] points at the stencil's k-th neighbour line (offset k - kGhost)
// and every line holds n values. The rows are copied into restrict-qualified locals so the loop is a
// plain element-wise loop that the compiler vectorises.
template <class Scheme>
inline void line_derivatives(const float* const* rows, int n, float inv_dx, float* __restrict dm,
                             float* __restrict dp) {
  constexpr int W = 2 * Scheme::kGhost + 1;
  const float* __restrict r[W];
  for (int k = 0; k < W; ++k) r[k] = rows[k];
  if constexpr (W == 3) {
    const float* __restrict a = r[0];
    const float* __restrict b = r[1];
    const float* __restrict c = r[2];
    for (int j = 0; j < n; ++j) {
      float m, p;
      Scheme::from_values(a[j], b[j], c[j], inv_dx, m, p);
      dm[j] = m;
      dp[j] = p;
    }
  } else if constexpr (W == 5) {
    const float* __restrict a = r[0];
    const float* __restrict b = r[1];
    const float* __restrict c = r[2];
    const float* __restrict d = r[3];
    const float* __restrict e = r[4];
    for (int j = 0; j < n; ++j) {
      float m, p;
      Scheme::from_values(a[j], b[j], c[j], d[j], e[j], inv_dx, m, p);
      dm[j] = m;
      dp[j] = p;
    }
  } else {
    static_assert(W == 7);
    const float* __restrict a = r[0];
    const float* __restrict b = r[1];
    const float* __restrict c = r[2];
    const float* __restrict d = r[3];
    const float* __restrict e = r[4];
    const float* __restrict f = r[5];
    const float* __restrict g = r[6];
    for (int j = 0; j < n; ++j) {
      float m, p;
      Scheme::from_values(a[j], b[j], c[j], d[j], e[j], f[j], g[j], inv_dx, m, p);
      dm[j] = m;
      dp[j] = p;
    }
  }
}

}  // namespace hjarl::hj
