#pragma once
// Adam (Kingma & Ba 2015, Algorithm 1) over a flat parameter vector, in the form torch.optim.Adam computes:
//   t <- t + 1,   m <- beta1 m + (1 - beta1) g,   v <- beta2 v + (1 - beta2) g^2,
//   theta <- theta - lr * (m / (1 - beta1^t)) / (sqrt(v / (1 - beta2^t)) + eps).
// eps is configurable because it matters for PPO: CleanRL uses 1e-5 instead of the paper's 1e-8.
// The learning rate is an argument of step() so that annealing (or a per-group rate) needs no state here.
// Separate learning rates for actor and critic (the quadrotor runs): one Adam per segment of theta.
#include <cstdint>

#include "hjarl/nn/eigen_types.hpp"

namespace hjarl::nn {

struct AdamConfig {
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
};

template <class S>
class Adam {
 public:
  Adam() = default;
  // Throws std::invalid_argument on betas outside [0, 1) or a negative eps.
  Adam(Index size, AdamConfig config = {});

  // One step on theta (size() entries) with gradient grad. Allocates nothing.
  void step(VectorRef<S> theta, const ConstVectorRef<S>& grad, double lr);

  Index size() const { return m_.size(); }
  const AdamConfig& config() const { return config_; }
  std::int64_t step_count() const { return t_; }
  const Vector<S>& first_moment() const { return m_; }   // m
  const Vector<S>& second_moment() const { return v_; }  // v

  // Restores a saved state (serialisation.hpp); sizes must match size().
  void set_state(std::int64_t t, const ConstVectorRef<S>& m, const ConstVectorRef<S>& v);

 private:
  AdamConfig config_{};
  std::int64_t t_ = 0;
  Vector<S> m_;
  Vector<S> v_;
};

}  // namespace hjarl::nn
