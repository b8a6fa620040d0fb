// GAE against a hand-computed example with a termination (no bootstrap) and a truncation (bootstrap from the
// final observation), the time-major multi-env layout, and the two limits lambda = 1 (discounted Monte-Carlo
// return with a bootstrap) and lambda = 0 (one-step TD error).
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "hjarl/rl/gae.hpp"

namespace hjarl::rl {
namespace {

TEST(Gae, HandComputedEpisodeWithTerminationAndTruncation) {
  // gamma = 0.9, lambda = 0.8 (gamma lambda = 0.72), one env, T = 5:
  //   t:            0     1      2     3     4
  //   r_t:          1     2      0.5   -1    3
  //   V(s_t):       0.5   1.0    0.2   0.4   0.3
  //   flags:              term         trunc
  //   V(s'_t):      1.0   (99)   0.4   2.0   0.6     (99: must be ignored; 2.0: V of the truncated episode's
  //                                                    final observation, not V(s_4) of the next episode)
  // delta_4 = 3 + 0.9*0.6 - 0.3 = 3.24                A_4 = 3.24
  // delta_3 = -1 + 0.9*2.0 - 0.4 = 0.4   (truncated)  A_3 = 0.4
  // delta_2 = 0.5 + 0.9*0.4 - 0.2 = 0.66              A_2 = 0.66 + 0.72*0.4 = 0.948
  // delta_1 = 2 + 0 - 1.0 = 1.0          (terminated) A_1 = 1.0
  // delta_0 = 1 + 0.9*1.0 - 0.5 = 1.4                 A_0 = 1.4 + 0.72*1.0 = 2.12
  // R_t = A_t + V(s_t) = 2.62, 2.0, 1.148, 0.8, 3.54
  const std::vector<double> rewards{1, 2, 0.5, -1, 3}, values{0.5, 1.0, 0.2, 0.4, 0.3},
      next_values{1.0, 99, 0.4, 2.0, 0.6};
  const std::vector<std::uint8_t> terminated{0, 1, 0, 0, 0}, truncated{0, 0, 0, 1, 0};
  std::vector<double> advantages(5), returns(5);
  compute_gae<double>({5, 1, rewards, values, next_values, terminated, truncated}, 0.9, 0.8, advantages, returns);
  const double expected_a[] = {2.12, 1.0, 0.948, 0.4, 3.24};
  const double expected_r[] = {2.62, 2.0, 1.148, 0.8, 3.54};
  for (int t = 0; t < 5; ++t) {
    EXPECT_NEAR(advantages[t], expected_a[t], 1e-12) << t;
    EXPECT_NEAR(returns[t], expected_r[t], 1e-12) << t;
  }

  // The same episode as env 1 of two, time-major (index t * 2 + e), next to an env 0 of zeros: env 1's numbers
  // must not change and env 0's must be exactly zero.
  std::vector<double> r2(10, 0), v2(10, 0), nv2(10, 0), a2(10), ret2(10);
  std::vector<std::uint8_t> term2(10, 0), trunc2(10, 0);
  for (int t = 0; t < 5; ++t) {
    r2[2 * t + 1] = rewards[t];
    v2[2 * t + 1] = values[t];
    nv2[2 * t + 1] = next_values[t];
    term2[2 * t + 1] = terminated[t];
    trunc2[2 * t + 1] = truncated[t];
  }
  compute_gae<double>({5, 2, r2, v2, nv2, term2, trunc2}, 0.9, 0.8, a2, ret2);
  for (int t = 0; t < 5; ++t) {
    EXPECT_NEAR(a2[2 * t + 1], expected_a[t], 1e-12) << t;
    EXPECT_EQ(a2[2 * t], 0.0) << t;
  }
}

TEST(Gae, LambdaOneIsTheBootstrappedDiscountedReturnAndLambdaZeroTheTdError) {
  const int T = 6;
  const double gamma = 0.95;
  std::vector<double> rewards{0.3, -0.2, 1.0, 0.0, 0.7, -1.1}, values{0.1, 0.4, -0.3, 0.8, 0.2, 0.5};
  std::vector<double> next_values(T);
  for (int t = 0; t + 1 < T; ++t) next_values[t] = values[t + 1];
  next_values[T - 1] = 0.9;  // V(s_T)
  const std::vector<std::uint8_t> none(T, 0);
  std::vector<double> advantages(T), returns(T);

  compute_gae<double>({T, 1, rewards, values, next_values, none, none}, gamma, 1.0, advantages, returns);
  for (int t = 0; t < T; ++t) {
    double g = std::pow(gamma, T - t) * 0.9;  // sum_k gamma^k r_{t+k} + gamma^(T-t) V(s_T)
    for (int k = t; k < T; ++k) g += std::pow(gamma, k - t) * rewards[k];
    EXPECT_NEAR(returns[t], g, 1e-12) << t;
  }
  compute_gae<double>({T, 1, rewards, values, next_values, none, none}, gamma, 0.0, advantages, returns);
  for (int t = 0; t < T; ++t) EXPECT_NEAR(advantages[t], rewards[t] + gamma * next_values[t] - values[t], 1e-14) << t;
}

TEST(Gae, RejectsMismatchedSizes) {
  std::vector<float> a(4), b(3), out(4), out2(4);
  std::vector<std::uint8_t> f(4, 0);
  EXPECT_THROW(compute_gae<float>({2, 2, a, b, a, f, f}, 0.99, 0.95, out, out2), std::invalid_argument);
}

}  // namespace
}  // namespace hjarl::rl
