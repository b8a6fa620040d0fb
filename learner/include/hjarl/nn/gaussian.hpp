#pragma once
// Diagonal Gaussian policy distribution with a state-independent log standard deviation:
//   pi(a | s) = N(a; mu(s), diag(sigma^2)),  sigma = exp(log_std),
//   log pi(a | s) = sum_i [ -(a_i - mu_i)^2 / (2 sigma_i^2) - log sigma_i - log(2 pi) / 2 ],
//   H[pi] = sum_i [ log sigma_i + (1 + log(2 pi)) / 2 ]   (the same for every state).
// Batches are act_dim x n, one column per sample (eigen_types.hpp). Nothing here allocates.
// Every function exists for float and for double.
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include "hjarl/nn/eigen_types.hpp"

namespace hjarl::nn {

// log pi(a_n | s_n) for every column n into log_prob (n entries).
void gaussian_log_prob(const ConstMatrixRef<float>& mean, const ConstVectorRef<float>& log_std,
                       const ConstMatrixRef<float>& actions, VectorRef<float> log_prob);
void gaussian_log_prob(const ConstMatrixRef<double>& mean, const ConstVectorRef<double>& log_std,
                       const ConstMatrixRef<double>& actions, VectorRef<double> log_prob);

// Back-propagates dL/d(log_prob) (n entries) through gaussian_log_prob: WRITES
//   dL/dmu_in      = dL/dlogp_n (a_in - mu_in) / sigma_i^2                      into dmean (act_dim x n),
//   dL/dlog_std_i  = sum_n dL/dlogp_n [ (a_in - mu_in)^2 / sigma_i^2 - 1 ]       into dlog_std (act_dim).
void gaussian_log_prob_backward(const ConstMatrixRef<float>& mean, const ConstVectorRef<float>& log_std,
                                const ConstMatrixRef<float>& actions, const ConstVectorRef<float>& dlog_prob,
                                MatrixRef<float> dmean, VectorRef<float> dlog_std);
void gaussian_log_prob_backward(const ConstMatrixRef<double>& mean, const ConstVectorRef<double>& log_std,
                                const ConstMatrixRef<double>& actions, const ConstVectorRef<double>& dlog_prob,
                                MatrixRef<double> dmean, VectorRef<double> dlog_std);

namespace detail {
template <class S>
S gaussian_entropy(const ConstVectorRef<S>& log_std) {
  const S per_dim = S(0.5) * (S(1) + std::log(S(2) * std::numbers::pi_v<S>));
  return log_std.sum() + per_dim * static_cast<S>(log_std.size());
}
}  // namespace detail

// H[pi], the entropy of one state's action distribution.
inline float gaussian_entropy(const ConstVectorRef<float>& log_std) { return detail::gaussian_entropy<float>(log_std); }
inline double gaussian_entropy(const ConstVectorRef<double>& log_std) { return detail::gaussian_entropy<double>(log_std); }

// dH/dlog_std_i = 1 for every i: ADDS dL/dH into every entry of dlog_std.
inline void gaussian_entropy_backward(float dentropy, VectorRef<float> dlog_std) { dlog_std.array() += dentropy; }
inline void gaussian_entropy_backward(double dentropy, VectorRef<double> dlog_std) { dlog_std.array() += dentropy; }

// One standard normal draw from a 64-bit uniform engine (std::mt19937_64 or any engine whose outputs
// span all 64 bits), by the Box-Muller transform. Written out rather than std::normal_distribution,
// whose algorithm differs between standard libraries: the same seed gives the same weights everywhere.
template <class Rng>
double standard_normal(Rng& rng) {
  static_assert(Rng::min() == 0 && Rng::max() == std::numeric_limits<std::uint64_t>::max(),
                "standard_normal needs an engine with 64 uniform bits per draw (e.g. std::mt19937_64)");
  // (k + 0.5) / 2^53 for a 53-bit k lies in (0, 1): log(u1) is finite.
  const double u1 = (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

// a = mu + sigma * eps with eps ~ N(0, I) drawn from rng, for one state (mean, log_std, action: act_dim each).
template <class MeanVector, class LogStdVector, class ActionVector, class Rng>
void sample_gaussian(const MeanVector& mean, const LogStdVector& log_std, Rng& rng, ActionVector&& action) {
  using S = typename MeanVector::Scalar;
  for (Index i = 0; i < mean.size(); ++i) {
    action[i] = mean[i] + std::exp(log_std[i]) * static_cast<S>(standard_normal(rng));
  }
}

}  // namespace hjarl::nn
