#pragma once
// Orthogonal initialisation (Saxe et al. 2014) with the gains of the PPO implementation details
// (Huang et al. 2022, CleanRL's layer_init): sqrt(2) for hidden layers, 0.01 for the policy-mean output
// layer (the initial policy is then nearly independent of the state), 1 for the value output; biases 0.
//
// A W of shape out x in is gain * Q with Q from the QR decomposition of an i.i.d. standard normal matrix,
// signs fixed by diag(R) as torch.nn.init.orthogonal_ does: the rows of W are orthogonal when out <= in
// (W W^T = gain^2 I_out), the columns when out >= in (W^T W = gain^2 I_in).
// Draws come from the caller's engine in a fixed order (actor layers, then critic layers, each W column-major),
// so one seed gives the same parameters on every machine.
#include <numbers>

#include "hjarl/nn/actor_critic.hpp"
#include "hjarl/nn/gaussian.hpp"

namespace hjarl::nn {

struct InitGains {
  double hidden = std::numbers::sqrt2;
  double policy_output = 0.01;
  double value_output = 1.0;
};

// gain * Q for a standard normal matrix `gaussian` (out x in), as described above.
Matrix<double> orthogonal_from_gaussian(const Matrix<double>& gaussian, double gain);

// Overwrites the layers of `layout` in theta: orthogonal weights with `hidden_gain` except the last layer's
// `output_gain`, zero biases.
template <class S, class Rng>
void orthogonal_init(const MlpLayout& layout, S* theta, Rng& rng, double hidden_gain, double output_gain) {
  for (Index l = 0; l < layout.num_layers(); ++l) {
    Matrix<double> gaussian(layout.fan_out(l), layout.fan_in(l));
    for (Index k = 0; k < gaussian.size(); ++k) gaussian.data()[k] = standard_normal(rng);
    const double gain = l + 1 == layout.num_layers() ? output_gain : hidden_gain;
    layout.weight(theta, l) = orthogonal_from_gaussian(gaussian, gain).template cast<S>();
    layout.bias(theta, l).setZero();
  }
}

// The whole agent: actor (hidden, policy_output), log_std = log_std_init for every action dimension
// (CleanRL: 0; the paper's quadrotor runs: -0.5), critic (hidden, value_output).
template <class S, class Rng>
void orthogonal_init(ActorCritic<S>& model, Rng& rng, double log_std_init = 0.0, InitGains gains = {}) {
  S* theta = model.parameters().data();
  orthogonal_init(model.actor(), theta + model.actor_offset(), rng, gains.hidden, gains.policy_output);
  model.log_std().setConstant(static_cast<S>(log_std_init));
  orthogonal_init(model.critic(), theta + model.critic_offset(), rng, gains.hidden, gains.value_output);
}

}  // namespace hjarl::nn
