// PPO: the minibatch loss's gradient against central differences (clipped surrogate and value loss with
// samples on both sides of the clip, advantage normalisation, entropy bonus); the clip zeroing exactly the
// gradients it should; one update on a fixed toy batch lowering the surrogate and value losses; approx-KL
// early stopping; learning-rate annealing; configuration checks.
#include <cmath>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "hjarl/nn/gaussian.hpp"
#include "hjarl/nn/init.hpp"
#include "hjarl/rl/ppo.hpp"

namespace hjarl::rl {
namespace {

using nn::ActorCritic;
using nn::ActorCriticSpec;

ActorCriticSpec toy_spec() {
  ActorCriticSpec spec;
  spec.obs_dim = 3;
  spec.act_dim = 2;
  spec.actor_hidden = {8, 8};
  spec.critic_hidden = {8};
  return spec;
}

// A batch collected by the model itself: actions sampled from pi, log-probs and values recorded; advantages
// and returns are fixed random numbers (what matters is that the update responds to them).
template <class S>
RolloutBuffer<S> toy_batch(const ActorCritic<S>& model, Index num_steps, Index num_envs, std::uint64_t seed) {
  RolloutBuffer<S> buffer(model.obs_dim(), model.act_dim(), num_steps, num_envs);
  std::mt19937_64 rng(seed);
  nn::ActorCriticWorkspace<S> ws(model, 1);
  nn::Vector<S> action(model.act_dim()), log_prob(1);
  for (Index i = 0; i < buffer.size(); ++i) {
    for (Index d = 0; d < model.obs_dim(); ++d) buffer.obs(d, i) = static_cast<S>(nn::standard_normal(rng));
    nn::forward(model, ws, buffer.obs.col(i));
    nn::sample_gaussian(ws.mean().col(0), model.log_std(), rng, action);
    buffer.actions.col(i) = action;
    nn::gaussian_log_prob(ws.mean(), model.log_std(), action, log_prob);
    buffer.log_probs[i] = log_prob[0];
    buffer.values[i] = ws.values()[0];
    buffer.advantages[i] = static_cast<S>(nn::standard_normal(rng));
    buffer.returns[i] = buffer.values[i] + static_cast<S>(0.5 * nn::standard_normal(rng));
  }
  return buffer;
}

template <class S>
ActorCritic<S> toy_model(std::uint64_t seed) {
  ActorCritic<S> model(toy_spec());
  std::mt19937_64 rng(seed);
  nn::orthogonal_init(model, rng, -0.5);
  // A larger policy output gain than 0.01 so that the mean depends visibly on the observation.
  model.parameters().head(model.actor().num_parameters()) *= S(3);
  return model;
}

TEST(PpoLoss, GradientMatchesCentralDifferencesOnBothSidesOfTheClips) {
  auto model = toy_model<double>(1);
  RolloutBuffer<double> buffer = toy_batch(model, 12, 2, 2);
  // Move the "old" policy and values away from the current ones by up to +-0.6 in log-ratio and value, so
  // that many samples sit outside the clip ranges, on both sides.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> offset(-0.6, 0.6);
  for (Index i = 0; i < buffer.size(); ++i) {
    buffer.log_probs[i] += offset(rng);
    buffer.values[i] += offset(rng);
  }
  PpoConfig config;
  config.ent_coef = 0.03;
  config.clip_vloss = true;
  config.norm_adv = true;
  PpoWorkspace<double> ws(model, buffer.size(), buffer.size());
  std::vector<Index> all(static_cast<std::size_t>(buffer.size()));
  for (Index i = 0; i < buffer.size(); ++i) all[static_cast<std::size_t>(i)] = i;
  gather_minibatch(buffer, all.data(), buffer.size(), ws);

  const PpoLoss at_theta = ppo_loss(model, ws, config, true);
  EXPECT_GT(at_theta.clip_fraction, 0.2);  // the test covers the clipped branches
  EXPECT_LT(at_theta.clip_fraction, 0.8);  // and the unclipped ones
  const nn::Vector<double> grad = ws.grad;
  double* theta = model.parameters().data();
  const double h = 1e-6;
  for (Index k = 0; k < model.num_parameters(); ++k) {
    const double saved = theta[k];
    theta[k] = saved + h;
    const double up = ppo_loss(model, ws, config, false).loss;
    theta[k] = saved - h;
    const double down = ppo_loss(model, ws, config, false).loss;
    theta[k] = saved;
    EXPECT_NEAR(grad[k], (up - down) / (2 * h), 1e-6 * std::max(1.0, std::abs(grad[k]))) << "theta[" << k << "]";
  }
  // Without value clipping too.
  config.clip_vloss = false;
  ppo_loss(model, ws, config, true);
  const Index c = model.critic_offset();
  for (Index k = c; k < model.num_parameters(); k += 7) {
    const double saved = theta[k];
    theta[k] = saved + h;
    const double up = ppo_loss(model, ws, config, false).loss;
    theta[k] = saved - h;
    const double down = ppo_loss(model, ws, config, false).loss;
    theta[k] = saved;
    EXPECT_NEAR(ws.grad[k], (up - down) / (2 * h), 1e-6 * std::max(1.0, std::abs(ws.grad[k]))) << "theta[" << k << "]";
  }
}

TEST(PpoLoss, TheClipRemovesExactlyTheGradientsBeyondIt) {
  auto model = toy_model<double>(4);
  RolloutBuffer<double> buffer = toy_batch(model, 16, 1, 5);
  PpoConfig config;
  config.ent_coef = 0.0;
  config.vf_coef = 0.0;  // only the surrogate
  config.norm_adv = false;
  PpoWorkspace<double> ws(model, 16, 16);
  std::vector<Index> all(16);
  for (Index i = 0; i < 16; ++i) all[static_cast<std::size_t>(i)] = i;

  // ratio = e^0.5 = 1.65 > 1 + 0.2 on every sample, and A > 0: the objective is already clipped in the
  // direction the update would push, so no gradient at all.
  RolloutBuffer<double> beyond = buffer;
  for (Index i = 0; i < 16; ++i) {
    beyond.log_probs[i] -= 0.5;
    beyond.advantages[i] = 1.0 + std::abs(beyond.advantages[i]);
  }
  gather_minibatch(beyond, all.data(), 16, ws);
  const PpoLoss clipped = ppo_loss(model, ws, config, true);
  EXPECT_EQ(clipped.clip_fraction, 1.0);
  EXPECT_EQ(ws.grad.head(model.policy_parameters()).cwiseAbs().maxCoeff(), 0.0);

  // Same ratios with A < 0: the unclipped term is the pessimistic one, and it keeps its gradient.
  for (Index i = 0; i < 16; ++i) beyond.advantages[i] = -beyond.advantages[i];
  gather_minibatch(beyond, all.data(), 16, ws);
  ppo_loss(model, ws, config, true);
  EXPECT_GT(ws.grad.head(model.policy_parameters()).norm(), 1e-3);

  // And through ppo_update: with every sample clipped that way the policy does not move at all (Adam with a
  // zero gradient takes a zero step), while the critic, with vf_coef > 0, does.
  for (Index i = 0; i < 16; ++i) beyond.advantages[i] = -beyond.advantages[i];
  config.vf_coef = 0.5;
  config.num_minibatches = 4;
  config.update_epochs = 1;  // one epoch: the ratios stay where they are for every minibatch
  PpoOptimiser<double> optimiser(model, config);
  std::mt19937_64 rng(6);
  const nn::Vector<double> before = model.parameters();
  ppo_update(model, optimiser, beyond, config, {1e-3, 1e-3}, rng, ws);
  EXPECT_EQ((model.parameters().head(model.policy_parameters()) - before.head(model.policy_parameters()))
                .cwiseAbs()
                .maxCoeff(),
            0.0);
  EXPECT_GT((model.parameters().tail(model.num_parameters() - model.critic_offset()) -
             before.tail(model.num_parameters() - model.critic_offset()))
                .norm(),
            0.0);
}

// Surrogate and value losses of the whole batch, normalised as the update normalises one full-batch minibatch.
PpoLoss batch_loss(const ActorCritic<float>& model, const RolloutBuffer<float>& buffer, const PpoConfig& config) {
  PpoWorkspace<float> ws(model, buffer.size(), buffer.size());
  std::vector<Index> all(static_cast<std::size_t>(buffer.size()));
  for (Index i = 0; i < buffer.size(); ++i) all[static_cast<std::size_t>(i)] = i;
  gather_minibatch(buffer, all.data(), buffer.size(), ws);
  return ppo_loss(model, ws, config, false);
}

TEST(PpoUpdate, OneUpdateOnAFixedBatchLowersTheSurrogateAndValueLosses) {
  auto model = toy_model<float>(7);
  const RolloutBuffer<float> buffer = toy_batch(model, 32, 2, 8);
  PpoConfig config;
  config.num_minibatches = 1;  // the loss evaluated below is then exactly the one optimised
  config.update_epochs = 10;
  config.ent_coef = 0.0;
  const PpoLoss before = batch_loss(model, buffer, config);
  EXPECT_NEAR(before.approx_kl, 0.0, 1e-6);  // the batch was collected by this very policy: ratio = 1
  EXPECT_EQ(before.clip_fraction, 0.0);

  PpoOptimiser<float> optimiser(model, config);
  PpoWorkspace<float> ws(model, buffer.size(), config.minibatch_size(buffer.size()));
  std::mt19937_64 rng(9);
  const PpoStats stats = ppo_update(model, optimiser, buffer, config, learning_rates(config, 1, 10), rng, ws);
  EXPECT_EQ(stats.epochs, 10);
  EXPECT_EQ(stats.minibatch_steps, 10);
  EXPECT_FALSE(stats.early_stopped);

  const PpoLoss after = batch_loss(model, buffer, config);
  EXPECT_LT(after.pg_loss, before.pg_loss - 1e-3);
  EXPECT_LT(after.v_loss, before.v_loss);
  EXPECT_GT(after.approx_kl, 0.0);
  // The clipped loss is the pessimistic bound: mean(max(-A r, -A clip(r))) >= mean(-A r), the unclipped loss.
  PpoConfig unclipped = config;
  unclipped.clip_coef = 1e9;
  EXPECT_GE(after.pg_loss, batch_loss(model, buffer, unclipped).pg_loss);
}

TEST(PpoUpdate, ApproxKlEarlyStopHappensBeforeTheOffendingStep) {
  auto model = toy_model<float>(10);
  const RolloutBuffer<float> buffer = toy_batch(model, 32, 2, 11);
  PpoConfig config;
  config.num_minibatches = 4;
  config.update_epochs = 5;
  config.target_kl = 1e-12;  // any change of the policy exceeds it
  config.target_kl_factor = 1.5;
  PpoOptimiser<float> optimiser(model, config);
  PpoWorkspace<float> ws(model, buffer.size(), config.minibatch_size(buffer.size()));
  std::mt19937_64 rng(12);
  const PpoStats stats = ppo_update(model, optimiser, buffer, config, {3e-4, 3e-4}, rng, ws);
  // The first minibatch sees ratio = 1 (KL 0) and steps; the second sees the moved policy and stops.
  EXPECT_TRUE(stats.early_stopped);
  EXPECT_EQ(stats.minibatch_steps, 1);
  EXPECT_EQ(stats.epochs, 1);
  EXPECT_GT(stats.approx_kl, 1.5e-12);
}

TEST(PpoUpdate, TheSameSeedGivesTheSameUpdate) {
  const auto run = [](std::uint64_t seed) {
    auto model = toy_model<float>(13);
    const RolloutBuffer<float> buffer = toy_batch(model, 16, 4, 14);
    PpoConfig config;
    config.num_minibatches = 4;
    PpoOptimiser<float> optimiser(model, config);
    PpoWorkspace<float> ws(model, buffer.size(), config.minibatch_size(buffer.size()));
    std::mt19937_64 rng(seed);
    ppo_update(model, optimiser, buffer, config, {3e-4, 1e-3}, rng, ws);
    return nn::Vector<float>(model.parameters());
  };
  EXPECT_EQ(run(1), run(1));
  EXPECT_NE(run(1), run(2));  // another shuffle, other minibatches
}

TEST(PpoConfig, LearningRateAnnealingAndValidation) {
  PpoConfig config;
  config.learning_rate = 3e-4;
  config.critic_learning_rate = 1e-3;
  EXPECT_DOUBLE_EQ(learning_rates(config, 1, 100).actor, 3e-4);
  EXPECT_DOUBLE_EQ(learning_rates(config, 1, 100).critic, 1e-3);
  EXPECT_DOUBLE_EQ(learning_rates(config, 51, 100).actor, 1.5e-4);
  EXPECT_NEAR(learning_rates(config, 100, 100).actor, 3e-6, 1e-18);  // frac = 1/100 on the last iteration
  config.anneal_lr = false;
  config.critic_learning_rate = 0.0;
  EXPECT_DOUBLE_EQ(learning_rates(config, 100, 100).actor, 3e-4);
  EXPECT_DOUBLE_EQ(learning_rates(config, 100, 100).critic, 3e-4);  // 0 = the policy's rate

  EXPECT_NO_THROW(PpoConfig{}.validate());
  PpoConfig bad;
  bad.clip_coef = 0.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = {};
  bad.gae_lambda = 1.5;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  // The paper's game runs: 2048 x 4 steps in minibatches of 64.
  PpoConfig paper;
  paper.num_minibatches = 128;
  EXPECT_EQ(paper.minibatch_size(2048 * 4), 64);
}

}  // namespace
}  // namespace hjarl::rl
