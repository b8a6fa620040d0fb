#include "hjarl/rl/gae.hpp"

#include <stdexcept>

namespace hjarl::rl {

template <class S>
void compute_gae(const GaeInput<S>& in, double gamma, double gae_lambda, std::span<S> advantages, std::span<S> returns) {
  const auto n = static_cast<std::size_t>(in.num_steps * in.num_envs);
  if (in.num_steps < 1 || in.num_envs < 1 || in.rewards.size() != n || in.values.size() != n ||
      in.next_values.size() != n || in.terminated.size() != n || in.truncated.size() != n ||
      advantages.size() != n || returns.size() != n) {
    throw std::invalid_argument("compute_gae: every array must have num_steps * num_envs entries");
  }
  const auto envs = static_cast<std::size_t>(in.num_envs);
  for (std::size_t e = 0; e < envs; ++e) {
    double next_advantage = 0.0;  // A_{t+1}
    for (std::size_t t = static_cast<std::size_t>(in.num_steps); t-- > 0;) {
      const std::size_t i = t * envs + e;
      const double bootstrap = in.terminated[i] ? 0.0 : static_cast<double>(in.next_values[i]);
      const double delta = in.rewards[i] + gamma * bootstrap - in.values[i];
      const bool done = in.terminated[i] || in.truncated[i];
      // The last step of the rollout needs no flag: A_T = 0 already cuts the recursion there.
      const double advantage = delta + (done ? 0.0 : gamma * gae_lambda * next_advantage);
      advantages[i] = static_cast<S>(advantage);
      returns[i] = static_cast<S>(advantage + in.values[i]);
      next_advantage = advantage;
    }
  }
}

template void compute_gae(const GaeInput<float>&, double, double, std::span<float>, std::span<float>);
template void compute_gae(const GaeInput<double>&, double, double, std::span<double>, std::span<double>);

}  // namespace hjarl::rl
