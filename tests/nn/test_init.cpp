// Orthogonal initialisation: W W^T = gain^2 I (out <= in) or W^T W = gain^2 I (out >= in) for every layer with
// the layer's gain, zero biases, the log-std start value, and reproducibility from the caller's engine.
#include <cmath>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "hjarl/nn/init.hpp"

namespace hjarl::nn {
namespace {

// max |W W^T - gain^2 I| for the short side.
double orthogonality_error(const Matrix<double>& w, double gain) {
  const Matrix<double> gram = w.rows() <= w.cols() ? Matrix<double>(w * w.transpose()) : Matrix<double>(w.transpose() * w);
  return (gram - gain * gain * Matrix<double>::Identity(gram.rows(), gram.cols())).cwiseAbs().maxCoeff();
}

TEST(OrthogonalInit, EveryLayerIsOrthogonalWithItsGain) {
  ActorCriticSpec spec;
  spec.obs_dim = 17;  // 17 -> 64 is tall, 64 -> 64 square, 64 -> 6 and 64 -> 1 wide
  spec.act_dim = 6;
  spec.actor_hidden = {64, 64};
  spec.critic_hidden = {80, 64};  // 64 -> 80 tall
  ActorCritic<double> model(spec);
  std::mt19937_64 rng(42);
  orthogonal_init(model, rng, -0.5);
  const double* theta = model.parameters().data();
  const double sqrt2 = std::sqrt(2.0);

  const double actor_gains[] = {sqrt2, sqrt2, 0.01};
  for (Index l = 0; l < model.actor().num_layers(); ++l) {
    const Matrix<double> w = model.actor().weight(theta + model.actor_offset(), l);
    EXPECT_LT(orthogonality_error(w, actor_gains[l]), 1e-12) << "actor layer " << l;
    EXPECT_TRUE(model.actor().bias(theta + model.actor_offset(), l).isZero(0.0)) << "actor layer " << l;
  }
  const double critic_gains[] = {sqrt2, sqrt2, 1.0};
  for (Index l = 0; l < model.critic().num_layers(); ++l) {
    const Matrix<double> w = model.critic().weight(theta + model.critic_offset(), l);
    EXPECT_LT(orthogonality_error(w, critic_gains[l]), 1e-12) << "critic layer " << l;
    EXPECT_TRUE(model.critic().bias(theta + model.critic_offset(), l).isZero(0.0)) << "critic layer " << l;
  }
  // The value output 64 -> 1 is a vector of norm exactly 1.
  EXPECT_NEAR(model.critic().weight(theta + model.critic_offset(), 2).norm(), 1.0, 1e-12);
  for (Index i = 0; i < spec.act_dim; ++i) EXPECT_EQ(model.log_std()[i], -0.5);
}

TEST(OrthogonalInit, FloatWeightsAreOrthogonalToFloatPrecision) {
  ActorCriticSpec spec;
  spec.obs_dim = 4;
  spec.act_dim = 1;
  ActorCritic<float> model(spec);
  std::mt19937_64 rng(1);
  orthogonal_init(model, rng);
  const Matrix<double> w = model.actor().weight(model.actor_theta(), 1).cast<double>();
  EXPECT_LT(orthogonality_error(w, std::sqrt(2.0)), 1e-6);
}

TEST(OrthogonalInit, TheSameSeedGivesTheSameParametersAndAnotherSeedOthers) {
  ActorCriticSpec spec;
  spec.obs_dim = 6;
  spec.act_dim = 2;
  ActorCritic<float> a(spec), b(spec), c(spec);
  std::mt19937_64 rng_a(123), rng_b(123), rng_c(124);
  orthogonal_init(a, rng_a);
  orthogonal_init(b, rng_b);
  orthogonal_init(c, rng_c);
  EXPECT_EQ(std::memcmp(a.parameters().data(), b.parameters().data(), sizeof(float) * a.num_parameters()), 0);
  EXPECT_GT((a.parameters() - c.parameters()).cwiseAbs().maxCoeff(), 0.01f);
}

}  // namespace
}  // namespace hjarl::nn
