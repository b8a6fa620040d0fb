#pragma once
// The PPO agent's networks: a Gaussian policy whose mean is an MLP of the observation and whose log-std is a
// free, state-independent parameter vector, and a value head V(s), a separate MLP with one output (as in
// CleanRL's continuous-action PPO: no shared trunk).
//
// All parameters live in ONE flat vector theta = [ actor MLP | log_std | critic MLP ], so Adam, global
// gradient-norm clipping and the byte format (serialisation.hpp) each see one contiguous vector; the three
// segments are views. A gradient vector has the same layout.
//
// Call order: forward (or forward_actor / forward_critic), then backward with the same workspace.
// After the workspace is built nothing here allocates (for inputs bound without a copy: eigen_types.hpp).
#include <vector>

#include "hjarl/nn/eigen_types.hpp"
#include "hjarl/nn/mlp.hpp"

namespace hjarl::nn {

struct ActorCriticSpec {
  Index obs_dim = 1;
  Index act_dim = 1;
  std::vector<Index> actor_hidden{64, 64};
  std::vector<Index> critic_hidden{64, 64};
  Activation activation = Activation::tanh;  // of both networks' hidden layers

  bool operator==(const ActorCriticSpec&) const = default;
};

template <class S>
class ActorCritic {
 public:
  // Parameters start at zero: initialise with orthogonal_init (init.hpp) or load them (serialisation.hpp).
  // Throws std::invalid_argument on a non-positive dimension or width.
  explicit ActorCritic(ActorCriticSpec spec);

  const ActorCriticSpec& spec() const { return spec_; }
  const MlpLayout& actor() const { return actor_; }    // obs_dim -> actor_hidden... -> act_dim (the mean)
  const MlpLayout& critic() const { return critic_; }  // obs_dim -> critic_hidden... -> 1
  Index obs_dim() const { return spec_.obs_dim; }
  Index act_dim() const { return spec_.act_dim; }

  Index num_parameters() const { return critic_offset() + critic_.num_parameters(); }
  Index actor_offset() const { return 0; }
  Index log_std_offset() const { return actor_.num_parameters(); }
  Index critic_offset() const { return log_std_offset() + spec_.act_dim; }
  // The actor segment of theta is the mean MLP and the log-std together: what a policy update changes.
  Index policy_parameters() const { return critic_offset(); }

  // Fixed-size views (theta cannot be resized through them).
  VectorView<S> parameters() { return {theta_.data(), theta_.size()}; }
  ConstVectorView<S> parameters() const { return {theta_.data(), theta_.size()}; }
  VectorView<S> log_std() { return {theta_.data() + log_std_offset(), spec_.act_dim}; }
  ConstVectorView<S> log_std() const { return {theta_.data() + log_std_offset(), spec_.act_dim}; }
  const S* actor_theta() const { return theta_.data() + actor_offset(); }
  const S* critic_theta() const { return theta_.data() + critic_offset(); }

 private:
  ActorCriticSpec spec_;
  MlpLayout actor_;
  MlpLayout critic_;
  Vector<S> theta_;
};

template <class S>
struct ActorCriticWorkspace {
  ActorCriticWorkspace() = default;
  ActorCriticWorkspace(const ActorCritic<S>& model, Index max_batch)
      : actor(model.actor(), max_batch), critic(model.critic(), max_batch) {}

  ConstMatrixView<S> mean() const { return actor.output(); }  // act_dim x n
  ConstVectorView<S> values() const { return {critic.output().data(), critic.batch}; }  // n

  MlpWorkspace<S> actor;
  MlpWorkspace<S> critic;
};

// mu(s) and V(s) for every column of obs (obs_dim x n): ws.mean(), ws.values().
template <class S>
void forward(const ActorCritic<S>& model, ActorCriticWorkspace<S>& ws, const ConstMatrixRef<S>& obs);
// Only the policy mean (inference on a worker or the robot), only the value (bootstrapping).
template <class S>
void forward_actor(const ActorCritic<S>& model, ActorCriticWorkspace<S>& ws, const ConstMatrixRef<S>& obs);
template <class S>
void forward_critic(const ActorCritic<S>& model, ActorCriticWorkspace<S>& ws, const ConstMatrixRef<S>& obs);

// From dL/dmu (act_dim x n), dL/dlog_std (act_dim) and dL/dV (n) of the last forward, WRITES dL/dtheta into
// grad (num_parameters() entries, theta's layout).
template <class S>
void backward(const ActorCritic<S>& model, ActorCriticWorkspace<S>& ws, const ConstMatrixRef<S>& dmean,
              const ConstVectorRef<S>& dlog_std, const ConstVectorRef<S>& dvalues, VectorRef<S> grad);

// Single observation (obs_dim entries): the deterministic action mu(s), a view into ws valid until the next
// forward; V(s).
template <class S>
ConstVectorView<S> mean_action(const ActorCritic<S>& model, ActorCriticWorkspace<S>& ws, const ConstVectorRef<S>& obs);
template <class S>
S value(const ActorCritic<S>& model, ActorCriticWorkspace<S>& ws, const ConstVectorRef<S>& obs);

}  // namespace hjarl::nn
