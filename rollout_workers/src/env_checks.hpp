#pragma once
// Private helpers shared by the environments: buffer checks (at the call boundary, cheap: no allocation
// on the good path) and clipping.
#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

namespace hjarl::sim::detail {

template <class T>
inline void check_size(std::string_view env, std::string_view what, std::span<T> s, int expected) {
  if (static_cast<int>(s.size()) != expected)
    throw std::invalid_argument(std::string(env) + ": " + std::string(what) + " has " + std::to_string(s.size()) +
                                " entries, expected " + std::to_string(expected));
}

inline void check_finite_state(std::string_view env, std::span<const double> s, int expected) {
  check_size(env, "state", s, expected);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!std::isfinite(s[i]))
      throw std::invalid_argument(std::string(env) + ": state entry " + std::to_string(i) + " is not finite");
}

inline void check_running(std::string_view env, bool done) {
  if (done) throw std::logic_error(std::string(env) + ": step() without a running episode (call reset() first)");
}

// Scales (x, y) onto the disk of `radius` when outside it. NaN input gives 0: a broken policy output must
// not turn into a NaN state.
inline void clip_to_disk(double& x, double& y, double radius) {
  if (!std::isfinite(x) || !std::isfinite(y)) {
    x = y = 0.0;
    return;
  }
  const double n = std::hypot(x, y);
  if (n > radius) {
    x *= radius / n;
    y *= radius / n;
  }
}

inline double clip(double x, double lo, double hi) {
  if (!std::isfinite(x)) return 0.5 * (lo + hi);
  return std::clamp(x, lo, hi);
}

// Angle wrapped to [-pi, pi).
inline double wrap_angle(double a) {
  constexpr double kPi = 3.14159265358979323846, kTwoPi = 2.0 * kPi;
  a = std::fmod(a + kPi, kTwoPi);
  if (a < 0) a += kTwoPi;
  return a - kPi;
}

}  // namespace hjarl::sim::detail
