// End to end on a tiny budget: PPO learns a one-step continuous control problem whose optimum is known.
// Each episode is one step: s ~ N(0, 1), reward -(a - 2 s)^2, then the episode terminates (so GAE must not
// bootstrap). The optimal deterministic policy is mu(s) = 2 s; a random 64-64 policy starts near mu = 0, an
// expected squared error of E[(2 s)^2] = 4. 40 updates of 256 steps, about 0.1 s.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "hjarl/nn/gaussian.hpp"
#include "hjarl/nn/init.hpp"
#include "hjarl/rl/ppo.hpp"

namespace hjarl::rl {
namespace {

// E[(mu(s) - 2 s)^2] over s ~ N(0, 1), by quadrature on [-2, 2].
double policy_error(const nn::ActorCritic<float>& model) {
  nn::ActorCriticWorkspace<float> ws(model, 1);
  double error = 0, weight = 0;
  for (double s = -2.0; s <= 2.0; s += 0.1) {
    nn::Vector<float> obs(1);
    obs << static_cast<float>(s);
    const double mu = nn::mean_action(model, ws, obs)[0];
    error += (mu - 2 * s) * (mu - 2 * s) * std::exp(-s * s / 2);  // weighted as s ~ N(0, 1)
    weight += std::exp(-s * s / 2);
  }
  return error / weight;
}

// E[|V(s) - E[r | s]|] over s ~ N(0, 1) with E[r | s] = -(mu(s) - 2 s)^2 - sigma^2 (the reward's mean under pi).
double value_error(const nn::ActorCritic<float>& model) {
  nn::ActorCriticWorkspace<float> ws(model, 1);
  const double var = std::exp(2.0 * model.log_std()[0]);
  double error = 0, weight = 0;
  for (double s = -2.0; s <= 2.0; s += 0.1) {
    nn::Vector<float> obs(1);
    obs << static_cast<float>(s);
    const double mu = nn::mean_action(model, ws, obs)[0];
    const double expected_reward = -(mu - 2 * s) * (mu - 2 * s) - var;
    error += std::abs(nn::value(model, ws, obs) - expected_reward) * std::exp(-s * s / 2);
    weight += std::exp(-s * s / 2);
  }
  return error / weight;
}

TEST(PpoLearns, OneStepContinuousControlOnATinyBudget) {
  nn::ActorCriticSpec spec;
  spec.obs_dim = 1;
  spec.act_dim = 1;
  nn::ActorCritic<float> model(spec);
  std::mt19937_64 rng(2025);
  nn::orthogonal_init(model, rng);

  PpoConfig config;
  config.num_minibatches = 8;
  config.update_epochs = 10;
  config.learning_rate = 3e-3;
  const Index num_steps = 32, num_envs = 8;
  const int iterations = 40;
  RolloutBuffer<float> buffer(1, 1, num_steps, num_envs);
  PpoOptimiser<float> optimiser(model, config);
  PpoWorkspace<float> ws(model, buffer.size(), config.minibatch_size(buffer.size()));
  nn::ActorCriticWorkspace<float> act_ws(model, 1);
  nn::Vector<float> obs(1), action(1), log_prob(1);

  const double initial_error = policy_error(model);
  for (int iteration = 1; iteration <= iterations; ++iteration) {
    for (Index i = 0; i < buffer.size(); ++i) {
      obs[0] = static_cast<float>(nn::standard_normal(rng));
      nn::forward(model, act_ws, obs);
      nn::sample_gaussian(act_ws.mean().col(0), model.log_std(), rng, action);
      nn::gaussian_log_prob(act_ws.mean(), model.log_std(), action, log_prob);
      buffer.obs(0, i) = obs[0];
      buffer.actions(0, i) = action[0];
      buffer.log_probs[i] = log_prob[0];
      buffer.values[i] = act_ws.values()[0];
      buffer.rewards[i] = -(action[0] - 2 * obs[0]) * (action[0] - 2 * obs[0]);
      buffer.terminated[static_cast<std::size_t>(i)] = 1;
      buffer.next_values[i] = 1e6f;  // garbage: a terminated step must never read it
    }
    buffer.compute_advantages(config.gamma, config.gae_lambda);
    ppo_update(model, optimiser, buffer, config, learning_rates(config, iteration, iterations), rng, ws);
  }
  const double final_error = policy_error(model);
  EXPECT_GT(initial_error, 2.0);  // about E[(2 s)^2 | |s| <= 2] = 3.2 for mu near 0
  EXPECT_LT(final_error, 0.01) << "initial " << initial_error << ", final " << final_error;
  EXPECT_LT(value_error(model), 0.1) << "the value head learned the expected reward";  // it starts near 5
  EXPECT_LT(model.log_std()[0], 0.0f);       // and the policy grew more certain
}

}  // namespace
}  // namespace hjarl::rl
