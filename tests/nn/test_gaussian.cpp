// The diagonal Gaussian against closed forms: log N(a; mu, sigma^2) of one and several dimensions, the
// entropy 1/2 log(2 pi e sigma^2) per dimension; and the sampler's moments and reproducibility.
#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "hjarl/nn/gaussian.hpp"

namespace hjarl::nn {
namespace {

using std::numbers::pi;

TEST(Gaussian, LogProbMatchesTheDensityFormula) {
  // One dimension, standard normal at a = 1: log(exp(-1/2) / sqrt(2 pi)) = -1/2 - log(2 pi)/2.
  Matrix<double> mean(1, 1), action(1, 1);
  mean << 0.0;
  action << 1.0;
  Vector<double> log_std(1), log_prob(1);
  log_std << 0.0;
  gaussian_log_prob(mean, log_std, action, log_prob);
  EXPECT_NEAR(log_prob[0], -0.5 - 0.5 * std::log(2 * pi), 1e-15);

  // Two dimensions, two samples: the product of two univariate densities N(a; mu, sigma^2) =
  // exp(-(a - mu)^2 / (2 sigma^2)) / (sigma sqrt(2 pi)), evaluated directly.
  const auto density = [](double a, double mu, double sigma) {
    return std::exp(-(a - mu) * (a - mu) / (2 * sigma * sigma)) / (sigma * std::sqrt(2 * pi));
  };
  Matrix<double> mean2(2, 2), action2(2, 2);
  mean2 << 0.5, -1.0,
           2.0, 0.0;
  action2 << 1.5, -0.7,
             1.0, 0.3;
  Vector<double> log_std2(2), log_prob2(2);
  log_std2 << std::log(0.5), std::log(2.0);
  gaussian_log_prob(mean2, log_std2, action2, log_prob2);
  EXPECT_NEAR(log_prob2[0], std::log(density(1.5, 0.5, 0.5) * density(1.0, 2.0, 2.0)), 1e-13);
  EXPECT_NEAR(log_prob2[1], std::log(density(-0.7, -1.0, 0.5) * density(0.3, 0.0, 2.0)), 1e-13);

  // float agrees with the double closed form to float precision.
  Matrix<float> meanf = mean2.cast<float>(), actionf = action2.cast<float>();
  Vector<float> log_stdf = log_std2.cast<float>(), log_probf(2);
  gaussian_log_prob(meanf, log_stdf, actionf, log_probf);
  EXPECT_NEAR(log_probf[0], log_prob2[0], 1e-5);
  EXPECT_NEAR(log_probf[1], log_prob2[1], 1e-5);
}

TEST(Gaussian, EntropyMatchesTheClosedForm) {
  Vector<double> log_std(3);
  log_std << -0.5, 0.0, std::log(3.0);
  const double expected = 0.5 * std::log(2 * pi * std::exp(1.0) * std::exp(-1.0)) +  // sigma^2 = e^-1
                          0.5 * std::log(2 * pi * std::exp(1.0)) +                    // sigma = 1
                          0.5 * std::log(2 * pi * std::exp(1.0) * 9.0);               // sigma = 3
  EXPECT_NEAR(gaussian_entropy(log_std), expected, 1e-14);
  // Per dimension of a unit normal: 1.4189385332046727 (the tabulated value).
  Vector<double> zero = Vector<double>::Zero(1);
  EXPECT_NEAR(gaussian_entropy(zero), 1.4189385332046727, 1e-15);
}

TEST(Gaussian, StandardNormalHasUnitMomentsAndIsReproducible) {
  std::mt19937_64 rng(2024);
  const int n = 200000;
  double sum = 0, sum2 = 0, sum4 = 0;
  for (int k = 0; k < n; ++k) {
    const double z = standard_normal(rng);
    sum += z;
    sum2 += z * z;
    sum4 += z * z * z * z;
  }
  // Standard errors: mean 1/sqrt(n) = 0.0022, variance sqrt(2/n) = 0.0032, fourth moment sqrt(96/n) = 0.022.
  EXPECT_NEAR(sum / n, 0.0, 0.012);
  EXPECT_NEAR(sum2 / n, 1.0, 0.016);
  EXPECT_NEAR(sum4 / n, 3.0, 0.11);

  std::mt19937_64 a(5), b(5);
  for (int k = 0; k < 100; ++k) EXPECT_EQ(standard_normal(a), standard_normal(b));
}

TEST(Gaussian, SamplesHaveTheRequestedMeanAndStd) {
  Vector<double> mean(2), log_std(2), action(2);
  mean << 1.0, -3.0;
  log_std << std::log(0.5), std::log(2.0);
  std::mt19937_64 rng(99);
  const int n = 100000;
  Vector<double> sum = Vector<double>::Zero(2), sum2 = Vector<double>::Zero(2);
  for (int k = 0; k < n; ++k) {
    sample_gaussian(mean, log_std, rng, action);
    sum += action;
    sum2 += action.cwiseAbs2();
  }
  const Vector<double> m = sum / n;
  const Vector<double> sd = (sum2 / n - m.cwiseAbs2()).cwiseSqrt();
  EXPECT_NEAR(m[0], 1.0, 5 * 0.5 / std::sqrt(n));
  EXPECT_NEAR(m[1], -3.0, 5 * 2.0 / std::sqrt(n));
  EXPECT_NEAR(sd[0], 0.5, 0.01);
  EXPECT_NEAR(sd[1], 2.0, 0.04);
}

}  // namespace
}  // namespace hjarl::nn
