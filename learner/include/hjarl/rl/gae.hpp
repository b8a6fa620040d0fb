#pragma once
// Generalised advantage estimation (Schulman et al. 2016), GAE(gamma, lambda), with correct time limits
// (Pardo et al. 2018): an episode that ENDS (terminated) has no value beyond its last step; one that is CUT
// by a time limit or by the end of the rollout (truncated) is bootstrapped with the value of the observation
// it reached. Per step t of one environment:
//   delta_t = r_t + gamma (1 - terminated_t) V(s'_t) - V(s_t)
//   A_t     = delta_t + gamma lambda (1 - done_t) A_{t+1},   done_t = terminated_t or truncated_t,  A_T = 0
//   R_t     = A_t + V(s_t)   (the value target, CleanRL's `returns`)
// where s'_t is the observation step t returned, before any reset: V(s'_t) = V(s_{t+1}) while the episode goes
// on, V(final observation) when truncated at t, and for the last step of the rollout V(s_T), the value of the
// observation the next rollout starts from.
//
// Layout: T steps x E environments, time-major (index t * E + e), as CleanRL's (num_steps, num_envs) buffers.
#include <cstdint>
#include <span>

namespace hjarl::rl {

template <class S>
struct GaeInput {
  std::int64_t num_steps = 0;  // T
  std::int64_t num_envs = 0;   // E
  std::span<const S> rewards;                 // r_t, T*E
  std::span<const S> values;                  // V(s_t), T*E
  std::span<const S> next_values;             // V(s'_t), T*E (read only where terminated_t is 0)
  std::span<const std::uint8_t> terminated;   // 1 when step t ended the episode (no bootstrap), T*E
  std::span<const std::uint8_t> truncated;    // 1 when step t was cut by a time limit (bootstrap), T*E
};

// Writes A_t into advantages and R_t into returns (T*E each). Throws std::invalid_argument on a size mismatch.
// Sums in double (long horizons with gamma near 1 add many terms). Allocates nothing.
// Instantiated for float and double.
template <class S>
void compute_gae(const GaeInput<S>& in, double gamma, double gae_lambda, std::span<S> advantages, std::span<S> returns);

}  // namespace hjarl::rl
