#pragma once
// Branch-free float sine and cosine, so that dynamics with angles vectorise in the solver's inner loop
// (std::sin / std::cos are library calls that stop the loop from vectorising without -ffast-math).
// Cody-Waite reduction by pi/2 and Cephes' minimax polynomials on [-pi/4, pi/4]: error below 2e-7
// absolute for |x| < 1e3 (tests/hj/test_fast_trig.cpp holds it to std::sin / std::cos).
#include <cmath>

#include "hjarl/hj/inline.hpp"

namespace hjarl::hj {

HJARL_INLINE void fast_sincos(float x, float& s, float& c) {
  // k = round(x / (pi / 2)) by the 1.5 * 2^23 trick: plain arithmetic (std::nearbyint is a call the
  // vectoriser does not always take), exact for |x / (pi / 2)| < 2^22.
  constexpr float kRound = 12582912.0f;
  const float k = (x * 0.636619772367581343f + kRound) - kRound;
  const float r = ((x - k * 1.5703125f) - k * 4.837512969970703125e-4f) - k * 7.54978995489188216e-8f;
  const float z = r * r;
  const float sr = ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f) * z * r + r;
  const float cr = ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z + 4.166664568298827e-2f) * z * z -
                   0.5f * z + 1.0f;
  // Quadrant q = k mod 4 maps (sin r, cos r) to (s, c, -s, -c) rotations; arithmetic, not branches,
  // so loops stay vectorisable: q odd swaps sine and cosine, bit 2 of q (resp. of q + 1) flips the sign.
  const int q = static_cast<int>(k) & 3;
  const float odd = static_cast<float>(q & 1);
  const float s0 = sr + odd * (cr - sr);
  const float c0 = cr + odd * (sr - cr);
  s = static_cast<float>(1 - (q & 2)) * s0;
  c = static_cast<float>(1 - ((q + 1) & 2)) * c0;
}

HJARL_INLINE float fast_sin(float x) {
  float s, c;
  fast_sincos(x, s, c);
  return s;
}
HJARL_INLINE float fast_cos(float x) {
  float s, c;
  fast_sincos(x, s, c);
  return c;
}

}  // namespace hjarl::hj
