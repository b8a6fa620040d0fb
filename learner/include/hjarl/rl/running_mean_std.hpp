#pragma once
// Running per-dimension mean and variance (the statistics of observation and reward normalisation), merged
// batch by batch with the parallel form of Welford's algorithm (Chan, Golub & LeVeque 1979):
//   n = n_a + n_b,  delta = mean_b - mean_a,  mean = mean_a + delta n_b / n,
//   M2 = M2_a + M2_b + delta^2 n_a n_b / n,   var = M2 / n  (population variance, as gym's RunningMeanStd).
// Unlike the naive sum-of-squares form this does not cancel catastrophically when |mean| >> std.
// Statistics in double whatever the sample type. Merging is associative, so workers' statistics combine.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "hjarl/nn/eigen_types.hpp"
#include "hjarl/nn/serialisation.hpp"

namespace hjarl::rl {

class RunningMeanStd {
 public:
  RunningMeanStd() = default;
  explicit RunningMeanStd(Eigen::Index dim) : mean_(Eigen::VectorXd::Zero(dim)), m2_(Eigen::VectorXd::Zero(dim)) {}

  Eigen::Index dim() const { return mean_.size(); }
  double count() const { return count_; }
  const Eigen::VectorXd& mean() const { return mean_; }
  const Eigen::VectorXd& m2() const { return m2_; }
  // Population variance; 1 before any sample, so that normalising with no statistics changes only the scale by 1.
  double var(Eigen::Index i) const { return count_ > 0 ? m2_[i] / count_ : 1.0; }

  // A batch with one column per sample (dim x n), float or double. Allocates nothing.
  template <class Derived>
  void update(const Eigen::MatrixBase<Derived>& batch) {
    if (batch.rows() != dim()) throw std::invalid_argument("RunningMeanStd::update: batch has the wrong dimension");
    const auto n = static_cast<double>(batch.cols());
    if (n == 0) return;
    for (Eigen::Index i = 0; i < dim(); ++i) {
      // Two-pass moments of the batch itself, then one Chan merge.
      double batch_mean = 0;
      for (Eigen::Index k = 0; k < batch.cols(); ++k) batch_mean += static_cast<double>(batch(i, k));
      batch_mean /= n;
      double batch_m2 = 0;
      for (Eigen::Index k = 0; k < batch.cols(); ++k) {
        const double d = static_cast<double>(batch(i, k)) - batch_mean;
        batch_m2 += d * d;
      }
      merge_dimension(i, n, batch_mean, batch_m2);
    }
    count_ += n;
  }

  // Combines another set of statistics (e.g. a worker's) into this one.
  void merge(const RunningMeanStd& other) {
    if (other.dim() != dim()) throw std::invalid_argument("RunningMeanStd::merge: dimensions differ");
    if (other.count_ == 0) return;
    for (Eigen::Index i = 0; i < dim(); ++i) merge_dimension(i, other.count_, other.mean_[i], other.m2_[i]);
    count_ += other.count_;
  }

  // Restores saved statistics (a checkpoint or the weights message).
  void set_state(double count, const Eigen::VectorXd& mean, const Eigen::VectorXd& m2) {
    if (mean.size() != dim() || m2.size() != dim() || !(count >= 0)) {
      throw std::invalid_argument("RunningMeanStd::set_state: sizes differ or negative count");
    }
    count_ = count;
    mean_ = mean;
    m2_ = m2;
  }
  // The same from raw little-endian float64 arrays of dim() entries each (any alignment: a view into a received
  // buffer), into the existing storage: allocates nothing, so a worker takes each broadcast's statistics in place.
  void set_state(double count, const void* mean, const void* m2) {
    if (!(count >= 0)) throw std::invalid_argument("RunningMeanStd::set_state: negative or NaN count");
    count_ = count;
    std::memcpy(mean_.data(), mean, sizeof(double) * static_cast<std::size_t>(dim()));
    std::memcpy(m2_.data(), m2, sizeof(double) * static_cast<std::size_t>(dim()));
  }

  // x <- clip((x - mean) / sqrt(var + epsilon), -clip, clip) in place, column per sample (gym's defaults:
  // epsilon 1e-8, clip 10). Allocates nothing.
  template <class Derived>
  void normalise(Eigen::MatrixBase<Derived>& x, double clip = 10.0, double epsilon = 1e-8) const {
    using S = typename Derived::Scalar;
    for (Eigen::Index i = 0; i < dim(); ++i) {
      const double scale = 1.0 / std::sqrt(var(i) + epsilon);
      for (Eigen::Index k = 0; k < x.cols(); ++k) {
        const double z = (static_cast<double>(x(i, k)) - mean_[i]) * scale;
        x(i, k) = static_cast<S>(std::fmin(std::fmax(z, -clip), clip));
      }
    }
  }

 private:
  void merge_dimension(Eigen::Index i, double n_b, double mean_b, double m2_b) {
    const double n_a = count_;
    const double n = n_a + n_b;
    const double delta = mean_b - mean_[i];
    mean_[i] += delta * n_b / n;
    m2_[i] += m2_b + delta * delta * n_a * n_b / n;
  }

  double count_ = 0;
  Eigen::VectorXd mean_;
  Eigen::VectorXd m2_;
};

// The statistics as a sealed buffer (hjarl_nn's envelope, kind running_mean_std), to travel with the weights
// and into checkpoints. Body: u64 dim, f64 count, f64 mean[dim], f64 M2[dim]. Loading throws
// nn::SerialisationError on any corruption or inconsistency (malformed for a wrong body size or a negative count).
nn::Bytes save_running_mean_std(const RunningMeanStd& rms);
RunningMeanStd load_running_mean_std(nn::ByteView bytes);
// The same into existing statistics of the buffer's dimension (architecture_mismatch otherwise). Allocates nothing.
void load_running_mean_std(nn::ByteView bytes, RunningMeanStd& into);

// Reward scaling of the PPO implementation details (gym's NormalizeReward): rewards are divided by the running
// standard deviation of the discounted return G <- gamma G + r, tracked per environment and reset to 0 after the
// step that ends an episode (gym multiplies by (1 - terminated) before adding r, which starts the new return one
// step early); the mean is not subtracted (that would change the incentive to keep an episode going).
class RewardScaler {
 public:
  RewardScaler() = default;
  RewardScaler(Eigen::Index num_envs, double gamma)
      : gamma_(gamma), discounted_return_(Eigen::VectorXd::Zero(num_envs)), return_rms_(1) {}

  // rewards (num_envs) are scaled in place; episode_ended[e] != 0 (terminated or truncated) resets env e's
  // return after this step.
  template <class Derived, class Flags>
  void scale(Eigen::MatrixBase<Derived>& rewards, const Flags& episode_ended, double epsilon = 1e-8) {
    using S = typename Derived::Scalar;
    if (rewards.size() != discounted_return_.size()) throw std::invalid_argument("RewardScaler: wrong env count");
    for (Eigen::Index e = 0; e < rewards.size(); ++e) {
      discounted_return_[e] = gamma_ * discounted_return_[e] + static_cast<double>(rewards(e));
    }
    return_rms_.update(discounted_return_.transpose());
    const double inv_std = 1.0 / std::sqrt(return_rms_.var(0) + epsilon);
    for (Eigen::Index e = 0; e < rewards.size(); ++e) {
      rewards(e) = static_cast<S>(static_cast<double>(rewards(e)) * inv_std);
      if (episode_ended[static_cast<std::size_t>(e)]) discounted_return_[e] = 0.0;
    }
  }

  const RunningMeanStd& statistics() const { return return_rms_; }
  RunningMeanStd& statistics() { return return_rms_; }
  // The per-environment discounted returns G (checkpoints restore them with the statistics).
  const Eigen::VectorXd& discounted_returns() const { return discounted_return_; }
  void set_discounted_returns(const Eigen::VectorXd& g) {
    if (g.size() != discounted_return_.size()) throw std::invalid_argument("RewardScaler: wrong env count");
    discounted_return_ = g;
  }
  double gamma() const { return gamma_; }

 private:
  double gamma_ = 0.99;
  Eigen::VectorXd discounted_return_;
  RunningMeanStd return_rms_;
};

}  // namespace hjarl::rl
