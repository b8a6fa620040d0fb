#include "hjarl/nn/gaussian.hpp"

#include <stdexcept>

namespace hjarl::nn {

namespace {

template <class S>
void check_shapes(const char* where, const ConstMatrixRef<S>& mean, const ConstVectorRef<S>& log_std,
                  const ConstMatrixRef<S>& actions, Index n_out) {
  if (mean.rows() != log_std.size() || actions.rows() != mean.rows() || actions.cols() != mean.cols() ||
      n_out != mean.cols()) {
    throw std::invalid_argument(std::string(where) +
                                ": mean, actions (act_dim x n), log_std (act_dim) and the per-sample output (n) "
                                "disagree in size");
  }
}

template <class S>
void log_prob_impl(const ConstMatrixRef<S>& mean, const ConstVectorRef<S>& log_std,
                       const ConstMatrixRef<S>& actions, VectorRef<S> log_prob) {
  check_shapes<S>("gaussian_log_prob", mean, log_std, actions, log_prob.size());
  const S half_log_two_pi = S(0.5) * std::log(S(2) * std::numbers::pi_v<S>);
  // Constant part: -sum_i (log sigma_i + log(2 pi) / 2).
  const S constant = -(log_std.sum() + half_log_two_pi * static_cast<S>(log_std.size()));
  for (Index n = 0; n < mean.cols(); ++n) {
    // ((a - mu) / sigma)^2 with 1/sigma = exp(-log_std): no division, no overflow for very negative log_std.
    const S quadratic = ((actions.col(n) - mean.col(n)).array() * (-log_std.array()).exp()).square().sum();
    log_prob[n] = constant - S(0.5) * quadratic;
  }
}

template <class S>
void log_prob_backward_impl(const ConstMatrixRef<S>& mean, const ConstVectorRef<S>& log_std,
                                const ConstMatrixRef<S>& actions, const ConstVectorRef<S>& dlog_prob,
                                MatrixRef<S> dmean, VectorRef<S> dlog_std) {
  check_shapes<S>("gaussian_log_prob_backward", mean, log_std, actions, dlog_prob.size());
  if (dmean.rows() != mean.rows() || dmean.cols() != mean.cols() || dlog_std.size() != log_std.size()) {
    throw std::invalid_argument("gaussian_log_prob_backward: dmean or dlog_std has the wrong size");
  }
  dlog_std.setZero();
  for (Index n = 0; n < mean.cols(); ++n) {
    for (Index i = 0; i < mean.rows(); ++i) {
      const S inv_var = std::exp(S(-2) * log_std[i]);
      const S diff = actions(i, n) - mean(i, n);
      dmean(i, n) = dlog_prob[n] * diff * inv_var;
      dlog_std[i] += dlog_prob[n] * (diff * diff * inv_var - S(1));
    }
  }
}

}  // namespace

void gaussian_log_prob(const ConstMatrixRef<float>& mean, const ConstVectorRef<float>& log_std,
                       const ConstMatrixRef<float>& actions, VectorRef<float> log_prob) {
  log_prob_impl<float>(mean, log_std, actions, log_prob);
}
void gaussian_log_prob(const ConstMatrixRef<double>& mean, const ConstVectorRef<double>& log_std,
                       const ConstMatrixRef<double>& actions, VectorRef<double> log_prob) {
  log_prob_impl<double>(mean, log_std, actions, log_prob);
}
void gaussian_log_prob_backward(const ConstMatrixRef<float>& mean, const ConstVectorRef<float>& log_std,
                                const ConstMatrixRef<float>& actions, const ConstVectorRef<float>& dlog_prob,
                                MatrixRef<float> dmean, VectorRef<float> dlog_std) {
  log_prob_backward_impl<float>(mean, log_std, actions, dlog_prob, dmean, dlog_std);
}
void gaussian_log_prob_backward(const ConstMatrixRef<double>& mean, const ConstVectorRef<double>& log_std,
                                const ConstMatrixRef<double>& actions, const ConstVectorRef<double>& dlog_prob,
                                MatrixRef<double> dmean, VectorRef<double> dlog_std) {
  log_prob_backward_impl<double>(mean, log_std, actions, dlog_prob, dmean, dlog_std);
}

}  // namespace hjarl::nn
