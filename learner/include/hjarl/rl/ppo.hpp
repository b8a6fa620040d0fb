#pragma once
// Proximal policy optimisation (Schulman et al. 2017) with the details of "The 37 implementation details of
// PPO" (Huang et al. 2022), written to be read against CleanRL's ppo_continuous_action.py line by line.
//
// One update over a rollout buffer of T x E steps (batch_size = T E):
//   for epoch in 1..update_epochs:
//     shuffle the batch; for each minibatch of minibatch_size samples:
//       logratio = log pi(a|s) - log pi_old(a|s),  ratio = exp(logratio)
//       old_approx_kl = mean(-logratio),  approx_kl = mean((ratio - 1) - logratio)      (Schulman's k3)
//       clip_fraction = mean(|ratio - 1| > clip_coef)
//       A = (A - mean A) / (std A + 1e-8) per minibatch when norm_adv  (std with n - 1, as torch)
//       pg_loss = mean(max(-A ratio, -A clip(ratio, 1 - clip_coef, 1 + clip_coef)))
//       v_loss  = 1/2 mean(max((V - R)^2, (V_old + clip(V - V_old, -clip_coef, clip_coef) - R)^2))  when clip_vloss
//               = 1/2 mean((V - R)^2)                                                            otherwise
//       loss = pg_loss - ent_coef H[pi] + vf_coef v_loss
//       if target_kl > 0 and approx_kl > target_kl_factor * target_kl: stop the update (before this step)
//       clip the global gradient norm to max_grad_norm; Adam step
// The KL check is per minibatch and before the step, as Stable-Baselines3 does (whose rule the paper's
// "1.5 * 0.01" is); CleanRL checks once per epoch, after it.
#include <cstdint>
#include <random>
#include <vector>

#include "hjarl/nn/actor_critic.hpp"
#include "hjarl/nn/adam.hpp"
#include "hjarl/rl/gae.hpp"

namespace hjarl::rl {

using nn::Index;

// Hyper-parameters, CleanRL's names; defaults are CleanRL's ppo_continuous_action.py. The rollout size
// (num_envs, num_steps) is the buffer's. The paper's game runs: 2048 steps x 4 envs, num_minibatches = 128
// (minibatch 64), update_epochs = 15, ent_coef = 0, target_kl = 0.01 with target_kl_factor = 1.5.
struct PpoConfig {
  double learning_rate = 3e-4;         // Adam step size of the policy (mean MLP and log-std)
  double critic_learning_rate = 0.0;   // of the value head; 0 = learning_rate (CleanRL). The quadrotor runs: 1e-3
  bool anneal_lr = true;               // decay both rates linearly to 0 over the run (learning_rates())
  double gamma = 0.99;                 // discount
  double gae_lambda = 0.95;            // GAE lambda
  int num_minibatches = 32;            // minibatch_size = batch_size / num_minibatches (the last may be smaller)
  int update_epochs = 10;              // passes over the batch per update
  bool norm_adv = true;                // per-minibatch advantage normalisation
  double clip_coef = 0.2;              // epsilon of the clipped surrogate (and of the value clipping)
  bool clip_vloss = true;              // clipped value loss
  double ent_coef = 0.0;               // entropy bonus coefficient
  double vf_coef = 0.5;                // value loss coefficient
  double max_grad_norm = 0.5;          // global gradient-norm clip
  double target_kl = 0.0;              // early-stop threshold on approx_kl; <= 0 disables
  double target_kl_factor = 1.0;       // stop when approx_kl > target_kl_factor * target_kl (SB3 and the paper: 1.5)
  double adam_eps = 1e-5;              // CleanRL's Adam epsilon (torch's default is 1e-8)

  // Throws std::invalid_argument naming the first field out of range.
  void validate() const;
  Index minibatch_size(Index batch_size) const;
};

struct LearningRates {
  double actor = 0.0;
  double critic = 0.0;
};
// CleanRL's annealing: frac = 1 - (iteration - 1) / num_iterations for iteration = 1..num_iterations, rate =
// frac * configured rate (no annealing: frac = 1).
LearningRates learning_rates(const PpoConfig& config, std::int64_t iteration, std::int64_t num_iterations);

// One on-policy batch, T x E steps, sample index t * E + e, one column per sample.
template <class S>
struct RolloutBuffer {
  RolloutBuffer(Index obs_dim, Index act_dim, Index num_steps, Index num_envs);
  Index size() const { return num_steps * num_envs; }
  // advantages and returns from rewards, values, next_values and the flags (gae.hpp).
  void compute_advantages(double gamma, double gae_lambda);

  Index num_steps;
  Index num_envs;
  nn::Matrix<S> obs;                   // obs_dim x size: s_t
  nn::Matrix<S> actions;               // act_dim x size: a_t
  nn::Vector<S> log_probs;             // log pi_old(a_t | s_t)
  nn::Vector<S> values;                // V_old(s_t)
  nn::Vector<S> rewards;               // r_t
  nn::Vector<S> next_values;           // V_old(s'_t), see gae.hpp
  std::vector<std::uint8_t> terminated;
  std::vector<std::uint8_t> truncated;
  nn::Vector<S> advantages;            // A_t
  nn::Vector<S> returns;               // R_t = A_t + V_old(s_t)
};

// Both networks' optimisers: one Adam over the policy segment of theta and one over the critic segment, so
// each may have its own rate (element-wise Adam over two segments is the same as one Adam over both).
template <class S>
struct PpoOptimiser {
  PpoOptimiser(const nn::ActorCritic<S>& model, const PpoConfig& config);
  nn::Adam<S> actor;
  nn::Adam<S> critic;
};

// Everything one minibatch needs, allocated once for the largest minibatch.
template <class S>
struct PpoWorkspace {
  PpoWorkspace(const nn::ActorCritic<S>& model, Index batch_size, Index minibatch_size);

  nn::ActorCriticWorkspace<S> net;
  Index size = 0;  // samples in the gathered minibatch
  // The gathered minibatch (first `size` columns / entries).
  nn::Matrix<S> obs, actions;
  nn::Vector<S> old_log_probs, advantages, returns, old_values;
  // Intermediates.
  nn::Vector<S> normalised_advantages, log_probs, dlog_probs, dvalues, dlog_std;
  nn::Matrix<S> dmean;
  nn::Vector<S> grad;
  std::vector<Index> permutation;  // batch_size sample indices
};

// The terms of the minibatch loss; approx_kl and friends are diagnostics (no gradient).
struct PpoLoss {
  double loss = 0, pg_loss = 0, v_loss = 0, entropy = 0;
  double approx_kl = 0, old_approx_kl = 0, clip_fraction = 0;
};

// The PPO loss of the minibatch gathered in ws (ws.size samples) and, with `with_gradient`, d loss / d theta
// into ws.grad. Exposed so that its gradient can be checked against finite differences.
template <class S>
PpoLoss ppo_loss(const nn::ActorCritic<S>& model, PpoWorkspace<S>& ws, const PpoConfig& config, bool with_gradient);

// Copies samples indices[0 .. count) of the buffer into ws's minibatch.
template <class S>
void gather_minibatch(const RolloutBuffer<S>& buffer, const Index* indices, Index count, PpoWorkspace<S>& ws);

struct PpoStats {
  // Means over the minibatch steps taken (CleanRL logs the last minibatch's; the mean is less noisy).
  double policy_loss = 0, value_loss = 0, entropy = 0, clip_fraction = 0, grad_norm = 0;
  double old_approx_kl = 0;
  double approx_kl = 0;               // of the last minibatch evaluated: the one compared with target_kl
  double explained_variance = 0;      // 1 - Var[R - V_old] / Var[R] over the batch (NaN when Var[R] = 0)
  int epochs = 0;                     // epochs started
  std::int64_t minibatch_steps = 0;   // optimiser steps taken
  bool early_stopped = false;
};

// One PPO update of model from buffer (advantages and returns already computed). Shuffles with rng (a
// Fisher-Yates written out, so a seed gives the same minibatches on every standard library). Allocates nothing.
template <class S>
PpoStats ppo_update(nn::ActorCritic<S>& model, PpoOptimiser<S>& optimiser, const RolloutBuffer<S>& buffer,
                    const PpoConfig& config, const LearningRates& rates, std::mt19937_64& rng, PpoWorkspace<S>& ws);

}  // namespace hjarl::rl
