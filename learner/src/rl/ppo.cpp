#include "hjarl/rl/ppo.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "hjarl/nn/gaussian.hpp"
#include "hjarl/nn/gradient_clipping.hpp"

namespace hjarl::rl {

void PpoConfig::validate() const {
  const auto require = [](bool ok, const char* field, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("PpoConfig.") + field + ": " + what);
  };
  require(learning_rate >= 0 && std::isfinite(learning_rate), "learning_rate", "must be finite and >= 0");
  require(critic_learning_rate >= 0 && std::isfinite(critic_learning_rate), "critic_learning_rate",
          "must be finite and >= 0 (0 = learning_rate)");
  require(gamma >= 0 && gamma <= 1, "gamma", "must be in [0, 1]");
  require(gae_lambda >= 0 && gae_lambda <= 1, "gae_lambda", "must be in [0, 1]");
  require(num_minibatches >= 1, "num_minibatches", "must be at least 1");
  require(update_epochs >= 1, "update_epochs", "must be at least 1");
  require(clip_coef > 0, "clip_coef", "must be positive");
  require(ent_coef >= 0, "ent_coef", "must be >= 0");
  require(vf_coef >= 0, "vf_coef", "must be >= 0");
  require(max_grad_norm > 0, "max_grad_norm", "must be positive");
  require(target_kl_factor > 0, "target_kl_factor", "must be positive");
  require(adam_eps >= 0, "adam_eps", "must be >= 0");
}

Index PpoConfig::minibatch_size(Index batch_size) const {
  return std::max<Index>(1, (batch_size + num_minibatches - 1) / num_minibatches);
}

LearningRates learning_rates(const PpoConfig& config, std::int64_t iteration, std::int64_t num_iterations) {
  double frac = 1.0;
  if (config.anneal_lr) {
    if (num_iterations < 1 || iteration < 1 || iteration > num_iterations) {
      throw std::invalid_argument("learning_rates: iteration must be in 1..num_iterations");
    }
    frac = 1.0 - static_cast<double>(iteration - 1) / static_cast<double>(num_iterations);
  }
  const double critic = config.critic_learning_rate > 0 ? config.critic_learning_rate : config.learning_rate;
  return {frac * config.learning_rate, frac * critic};
}

template <class S>
RolloutBuffer<S>::RolloutBuffer(Index obs_dim, Index act_dim, Index num_steps_, Index num_envs_)
    : num_steps(num_steps_),
      num_envs(num_envs_),
      obs(nn::Matrix<S>::Zero(obs_dim, num_steps_ * num_envs_)),
      actions(nn::Matrix<S>::Zero(act_dim, num_steps_ * num_envs_)),
      log_probs(nn::Vector<S>::Zero(num_steps_ * num_envs_)),
      values(nn::Vector<S>::Zero(num_steps_ * num_envs_)),
      rewards(nn::Vector<S>::Zero(num_steps_ * num_envs_)),
      next_values(nn::Vector<S>::Zero(num_steps_ * num_envs_)),
      terminated(static_cast<std::size_t>(num_steps_ * num_envs_), 0),
      truncated(static_cast<std::size_t>(num_steps_ * num_envs_), 0),
      advantages(nn::Vector<S>::Zero(num_steps_ * num_envs_)),
      returns(nn::Vector<S>::Zero(num_steps_ * num_envs_)) {
  if (num_steps_ < 1 || num_envs_ < 1) throw std::invalid_argument("RolloutBuffer: needs at least one step and env");
}

template <class S>
void RolloutBuffer<S>::compute_advantages(double gamma, double gae_lambda) {
  const auto n = static_cast<std::size_t>(size());
  GaeInput<S> in{num_steps, num_envs, {rewards.data(), n}, {values.data(), n}, {next_values.data(), n},
                 terminated, truncated};
  compute_gae(in, gamma, gae_lambda, std::span<S>(advantages.data(), n), std::span<S>(returns.data(), n));
}

template <class S>
PpoOptimiser<S>::PpoOptimiser(const nn::ActorCritic<S>& model, const PpoConfig& config)
    : actor(model.policy_parameters(), {0.9, 0.999, config.adam_eps}),
      critic(model.num_parameters() - model.critic_offset(), {0.9, 0.999, config.adam_eps}) {}

template <class S>
PpoWorkspace<S>::PpoWorkspace(const nn::ActorCritic<S>& model, Index batch_size, Index minibatch_size)
    : net(model, minibatch_size),
      obs(model.obs_dim(), minibatch_size),
      actions(model.act_dim(), minibatch_size),
      old_log_probs(minibatch_size),
      advantages(minibatch_size),
      returns(minibatch_size),
      old_values(minibatch_size),
      normalised_advantages(minibatch_size),
      log_probs(minibatch_size),
      dlog_probs(minibatch_size),
      dvalues(minibatch_size),
      dlog_std(model.act_dim()),
      dmean(model.act_dim(), minibatch_size),
      grad(model.num_parameters()),
      permutation(static_cast<std::size_t>(batch_size)) {}

template <class S>
void gather_minibatch(const RolloutBuffer<S>& buffer, const Index* indices, Index count, PpoWorkspace<S>& ws) {
  if (count < 1 || count > ws.obs.cols()) throw std::invalid_argument("gather_minibatch: count exceeds the workspace");
  ws.size = count;
  for (Index j = 0; j < count; ++j) {
    const Index i = indices[j];
    ws.obs.col(j) = buffer.obs.col(i);
    ws.actions.col(j) = buffer.actions.col(i);
    ws.old_log_probs[j] = buffer.log_probs[i];
    ws.advantages[j] = buffer.advantages[i];
    ws.returns[j] = buffer.returns[i];
    ws.old_values[j] = buffer.values[i];
  }
}

template <class S>
PpoLoss ppo_loss(const nn::ActorCritic<S>& model, PpoWorkspace<S>& ws, const PpoConfig& config, bool with_gradient) {
  const Index n = ws.size;
  const auto obs = ws.obs.leftCols(n);
  const auto actions = ws.actions.leftCols(n);
  nn::forward(model, ws.net, obs);
  auto log_probs = ws.log_probs.head(n);
  nn::gaussian_log_prob(ws.net.mean(), model.log_std(), actions, log_probs);

  // Advantages, normalised over this minibatch (torch's std is the unbiased one).
  auto adv = ws.normalised_advantages.head(n);
  adv = ws.advantages.head(n);
  if (config.norm_adv && n > 1) {
    const S mean = adv.mean();
    const S adv_std = std::sqrt((adv.array() - mean).square().sum() / static_cast<S>(n - 1));
    adv = (adv.array() - mean) / (adv_std + S(1e-8));
  }

  const S clip = static_cast<S>(config.clip_coef);
  const S inv_n = S(1) / static_cast<S>(n);
  PpoLoss out;
  double pg_sum = 0, v_sum = 0, kl_sum = 0, old_kl_sum = 0, clipped = 0;
  for (Index k = 0; k < n; ++k) {
    const S logratio = log_probs[k] - ws.old_log_probs[k];
    const S ratio = std::exp(logratio);
    old_kl_sum += -logratio;
    kl_sum += (ratio - S(1)) - logratio;
    clipped += std::abs(ratio - S(1)) > clip ? 1.0 : 0.0;

    // Clipped surrogate: max of the two pessimistic losses. Inside the clip range both are -A ratio; outside
    // it, the clipped one is constant in theta, so the gradient is that of -A ratio exactly when that term is
    // the larger one and zero otherwise.
    const S pg1 = -adv[k] * ratio;
    const S pg2 = -adv[k] * std::clamp(ratio, S(1) - clip, S(1) + clip);
    const bool inside = ratio >= S(1) - clip && ratio <= S(1) + clip;
    pg_sum += std::max(pg1, pg2);
    // d(-A ratio)/d logp = -A ratio
    ws.dlog_probs[k] = (inside || pg1 >= pg2) ? -adv[k] * ratio * inv_n : S(0);

    const S v = ws.net.values()[k];
    const S diff = v - ws.returns[k];
    S dv = diff;  // d/dV of (V - R)^2 / 2
    if (config.clip_vloss) {
      const S delta = v - ws.old_values[k];
      const S v_clipped = ws.old_values[k] + std::clamp(delta, -clip, clip);
      const S unclipped_sq = diff * diff;
      const S clipped_sq = (v_clipped - ws.returns[k]) * (v_clipped - ws.returns[k]);
      // Same reasoning as the surrogate; `inside` decided on delta itself, as v_clipped == v may round differently.
      const bool v_inside = delta >= -clip && delta <= clip;
      v_sum += std::max(unclipped_sq, clipped_sq);
      dv = (v_inside || unclipped_sq >= clipped_sq) ? diff : S(0);
    } else {
      v_sum += diff * diff;
    }
    ws.dvalues[k] = static_cast<S>(config.vf_coef) * dv * inv_n;  // d(vf_coef * 1/2 mean(.))/dV
  }
  out.pg_loss = pg_sum / static_cast<double>(n);
  out.v_loss = 0.5 * v_sum / static_cast<double>(n);
  out.entropy = static_cast<double>(nn::gaussian_entropy(model.log_std()));  // the same for every state
  out.approx_kl = kl_sum / static_cast<double>(n);
  out.old_approx_kl = old_kl_sum / static_cast<double>(n);
  out.clip_fraction = clipped / static_cast<double>(n);
  out.loss = out.pg_loss - config.ent_coef * out.entropy + config.vf_coef * out.v_loss;

  if (with_gradient) {
    auto dmean = ws.dmean.leftCols(n);
    nn::gaussian_log_prob_backward(ws.net.mean(), model.log_std(), actions, ws.dlog_probs.head(n), dmean, ws.dlog_std);
    nn::gaussian_entropy_backward(static_cast<S>(-config.ent_coef), ws.dlog_std);
    nn::backward(model, ws.net, dmean, ws.dlog_std, ws.dvalues.head(n), ws.grad);
  }
  return out;
}

namespace {

// Uniform integer in [0, bound) by rejection (no modulo bias), from 64 uniform bits.
std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t bound) {
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % bound;
  std::uint64_t x;
  do {
    x = rng();
  } while (x >= limit);
  return x % bound;
}

template <class S>
double explained_variance(const nn::Vector<S>& values, const nn::Vector<S>& returns) {
  const auto n = static_cast<double>(returns.size());
  double mean_r = 0, mean_e = 0;
  for (Index i = 0; i < returns.size(); ++i) {
    mean_r += returns[i];
    mean_e += returns[i] - values[i];
  }
  mean_r /= n;
  mean_e /= n;
  double var_r = 0, var_e = 0;
  for (Index i = 0; i < returns.size(); ++i) {
    var_r += (returns[i] - mean_r) * (returns[i] - mean_r);
    const double e = returns[i] - values[i] - mean_e;
    var_e += e * e;
  }
  return var_r == 0 ? std::numeric_limits<double>::quiet_NaN() : 1.0 - var_e / var_r;
}

}  // namespace

template <class S>
PpoStats ppo_update(nn::ActorCritic<S>& model, PpoOptimiser<S>& optimiser, const RolloutBuffer<S>& buffer,
                    const PpoConfig& config, const LearningRates& rates, std::mt19937_64& rng, PpoWorkspace<S>& ws) {
  const Index batch = buffer.size();
  const Index minibatch = config.minibatch_size(batch);
  if (static_cast<Index>(ws.permutation.size()) != batch || ws.obs.cols() < minibatch) {
    throw std::invalid_argument("ppo_update: the workspace was built for another batch or minibatch size");
  }
  PpoStats stats;
  stats.explained_variance = explained_variance(buffer.values, buffer.returns);
  const Index policy_size = model.policy_parameters();
  const Index critic_size = model.num_parameters() - policy_size;
  for (Index i = 0; i < batch; ++i) ws.permutation[static_cast<std::size_t>(i)] = i;

  for (int epoch = 0; epoch < config.update_epochs && !stats.early_stopped; ++epoch) {
    ++stats.epochs;
    for (Index i = batch - 1; i > 0; --i) {  // Fisher-Yates
      const auto j = static_cast<Index>(uniform_below(rng, static_cast<std::uint64_t>(i + 1)));
      std::swap(ws.permutation[static_cast<std::size_t>(i)], ws.permutation[static_cast<std::size_t>(j)]);
    }
    for (Index start = 0; start < batch; start += minibatch) {
      const Index count = std::min(minibatch, batch - start);
      gather_minibatch(buffer, ws.permutation.data() + start, count, ws);
      const PpoLoss loss = ppo_loss(model, ws, config, /*with_gradient=*/true);
      stats.approx_kl = loss.approx_kl;
      if (config.target_kl > 0 && loss.approx_kl > config.target_kl_factor * config.target_kl) {
        stats.early_stopped = true;
        break;
      }
      const double grad_norm = nn::clip_grad_norm(ws.grad, static_cast<S>(config.max_grad_norm));
      optimiser.actor.step(model.parameters().head(policy_size), ws.grad.head(policy_size), rates.actor);
      optimiser.critic.step(model.parameters().tail(critic_size), ws.grad.tail(critic_size), rates.critic);
      ++stats.minibatch_steps;
      stats.policy_loss += loss.pg_loss;
      stats.value_loss += loss.v_loss;
      stats.entropy += loss.entropy;
      stats.clip_fraction += loss.clip_fraction;
      stats.old_approx_kl += loss.old_approx_kl;
      stats.grad_norm += grad_norm;
    }
  }
  if (stats.minibatch_steps > 0) {
    const auto steps = static_cast<double>(stats.minibatch_steps);
    stats.policy_loss /= steps;
    stats.value_loss /= steps;
    stats.entropy /= steps;
    stats.clip_fraction /= steps;
    stats.old_approx_kl /= steps;
    stats.grad_norm /= steps;
  }
  return stats;
}

#define HJARL_RL_INSTANTIATE(S)                                                                                  \
  template struct RolloutBuffer<S>;                                                                              \
  template struct PpoOptimiser<S>;                                                                               \
  template struct PpoWorkspace<S>;                                                                               \
  template void gather_minibatch(const RolloutBuffer<S>&, const Index*, Index, PpoWorkspace<S>&);                \
  template PpoLoss ppo_loss(const nn::ActorCritic<S>&, PpoWorkspace<S>&, const PpoConfig&, bool);                \
  template PpoStats ppo_update(nn::ActorCritic<S>&, PpoOptimiser<S>&, const RolloutBuffer<S>&, const PpoConfig&, \
                               const LearningRates&, std::mt19937_64&, PpoWorkspace<S>&);
HJARL_RL_INSTANTIATE(float)
HJARL_RL_INSTANTIATE(double)
#undef HJARL_RL_INSTANTIATE

}  // namespace hjarl::rl
