// Adam against two steps computed by hand (bias correction included), and global gradient-norm clipping.
#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "hjarl/nn/adam.hpp"
#include "hjarl/nn/gradient_clipping.hpp"

namespace hjarl::nn {
namespace {

TEST(Adam, TwoStepsMatchAHandComputation) {
  // beta1 = 0.9, beta2 = 0.999, eps = 1e-3 (large, so that its place in the formula is tested), lr = 0.1.
  Adam<double> adam(3, {0.9, 0.999, 1e-3});
  Vector<double> theta(3), g1(3), g2(3);
  theta << 1.0, -2.0, 0.5;
  g1 << 0.1, -0.2, 0.0;
  g2 << 0.3, 0.1, -0.4;

  // Step 1: m = 0.1 g1 = (0.01, -0.02, 0), v = 0.001 g1^2 = (1e-5, 4e-5, 0); bias corrections 0.1 and 0.001
  // give m_hat = g1, v_hat = g1^2, so the step is lr g1 / (|g1| + eps).
  adam.step(theta, g1, 0.1);
  EXPECT_EQ(adam.step_count(), 1);
  EXPECT_NEAR(adam.first_moment()[0], 0.01, 1e-16);
  EXPECT_NEAR(adam.second_moment()[1], 4e-5, 1e-18);
  EXPECT_NEAR(theta[0], 1.0 - 0.1 * 0.1 / (0.1 + 1e-3), 1e-15);
  EXPECT_NEAR(theta[1], -2.0 + 0.1 * 0.2 / (0.2 + 1e-3), 1e-15);
  EXPECT_EQ(theta[2], 0.5);  // zero gradient, zero moments: no move

  // Step 2: m = 0.9 m + 0.1 g2 = (0.039, -0.008, -0.04),
  //         v = 0.999 v + 0.001 g2^2 = (9.999e-5, 4.996e-5, 1.6e-4),
  //         1 - 0.9^2 = 0.19, 1 - 0.999^2 = 0.001999.
  const double theta1_0 = 1.0 - 0.1 * 0.1 / (0.1 + 1e-3);
  const double theta1_1 = -2.0 + 0.1 * 0.2 / (0.2 + 1e-3);
  adam.step(theta, g2, 0.1);
  EXPECT_EQ(adam.step_count(), 2);
  EXPECT_NEAR(adam.first_moment()[0], 0.039, 1e-15);
  EXPECT_NEAR(adam.first_moment()[2], -0.04, 1e-15);
  EXPECT_NEAR(adam.second_moment()[0], 9.999e-5, 1e-17);
  EXPECT_NEAR(adam.second_moment()[2], 1.6e-4, 1e-17);
  EXPECT_NEAR(theta[0], theta1_0 - 0.1 * (0.039 / 0.19) / (std::sqrt(9.999e-5 / 0.001999) + 1e-3), 1e-14);
  EXPECT_NEAR(theta[1], theta1_1 - 0.1 * (-0.008 / 0.19) / (std::sqrt(4.996e-5 / 0.001999) + 1e-3), 1e-14);
  EXPECT_NEAR(theta[2], 0.5 - 0.1 * (-0.04 / 0.19) / (std::sqrt(1.6e-4 / 0.001999) + 1e-3), 1e-14);
}

TEST(Adam, FloatFollowsTheSameSteps) {
  Adam<float> adam(1, {0.9, 0.999, 1e-5});
  Vector<float> theta(1), g(1);
  theta << 1.0f;
  g << 0.5f;
  adam.step(theta, g, 0.01);
  EXPECT_NEAR(theta[0], 1.0 - 0.01 * 0.5 / (0.5 + 1e-5), 1e-6);
}

TEST(Adam, RejectsBadConfigurationsAndSizes) {
  EXPECT_THROW(Adam<double>(2, {1.0, 0.999, 1e-8}), std::invalid_argument);
  EXPECT_THROW(Adam<double>(2, {0.9, 0.999, -1.0}), std::invalid_argument);
  Adam<double> adam(2);
  Vector<double> theta = Vector<double>::Zero(3);
  EXPECT_THROW(adam.step(theta, Vector<double>::Zero(3), 0.1), std::invalid_argument);
}

TEST(GradientClipping, ScalesTheGlobalNormExactlyAndKeepsTheDirection) {
  Vector<double> g(2);
  g << 3.0, 4.0;
  EXPECT_DOUBLE_EQ(clip_grad_norm(g, 1.0), 5.0);  // returns the norm before clipping
  EXPECT_DOUBLE_EQ(g[0], 0.6);
  EXPECT_DOUBLE_EQ(g[1], 0.8);

  Vector<double> small(2);
  small << 0.3, -0.4;
  EXPECT_DOUBLE_EQ(clip_grad_norm(small, 1.0), 0.5);
  EXPECT_EQ(small[0], 0.3);  // below the threshold: untouched
  EXPECT_EQ(small[1], -0.4);

  // A long float vector (the whole agent): the clipped norm is max_norm to float rounding.
  Vector<float> big = Vector<float>::Random(9157) * 10.0f;
  const Vector<float> direction = big.normalized();
  const float before = clip_grad_norm(big, 0.5f);
  EXPECT_GT(before, 0.5f);
  EXPECT_NEAR(big.cast<double>().norm(), 0.5, 1e-6);
  EXPECT_LT((big.normalized() - direction).cwiseAbs().maxCoeff(), 1e-6f);

  EXPECT_THROW(clip_grad_norm(g, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace hjarl::nn
