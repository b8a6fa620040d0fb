#include "hjarl/nn/actor_critic.hpp"

#include <stdexcept>
#include <string>

namespace hjarl::nn {

namespace {

MlpSpec network_spec(Index in, const std::vector<Index>& hidden, Index out, Activation activation) {
  MlpSpec spec{{in}, activation};
  spec.widths.insert(spec.widths.end(), hidden.begin(), hidden.end());
  spec.widths.push_back(out);
  return spec;
}

}  // namespace

template <class S>
ActorCritic<S>::ActorCritic(ActorCriticSpec spec)
    : spec_(std::move(spec)),
      actor_(network_spec(spec_.obs_dim, spec_.actor_hidden, spec_.act_dim, spec_.activation)),
      critic_(network_spec(spec_.obs_dim, spec_.critic_hidden, 1, spec_.activation)),
      theta_(Vector<S>::Zero(critic_offset() + critic_.num_parameters())) {}

template <class S>
void forward_actor(const ActorCritic<S>& model, ActorCriticWorkspace<S>& ws, const ConstMatrixRef<S>& obs) {
  mlp_forward(model.actor(), model.actor_theta(), ws.actor, obs);
}

template <class S>
void forward_critic(const ActorCritic<S>& model, ActorCriticWorkspace<S>& ws, const ConstMatrixRef<S>& obs) {
  mlp_forward(model.critic(), model.critic_theta(), ws.critic, obs);
}

template <class S>
void forward(const ActorCritic<S>& model, ActorCriticWorkspace<S>& ws, const ConstMatrixRef<S>& obs) {
  forward_actor(model, ws, obs);
  forward_critic(model, ws, obs);
}

template <class S>
void backward(const ActorCritic<S>& model, ActorCriticWorkspace<S>& ws, const ConstMatrixRef<S>& dmean,
              const ConstVectorRef<S>& dlog_std, const ConstVectorRef<S>& dvalues, VectorRef<S> grad) {
  if (grad.size() != model.num_parameters() || dlog_std.size() != model.act_dim()) {
    throw std::invalid_argument("ActorCritic backward: grad has " + std::to_string(grad.size()) +
                                " entries (expected " + std::to_string(model.num_parameters()) +
                                "), dlog_std " + std::to_string(dlog_std.size()) + " (expected " +
                                std::to_string(model.act_dim()) + ")");
  }
  mlp_backward(model.actor(), model.actor_theta(), ws.actor, dmean, grad.data() + model.actor_offset());
  grad.segment(model.log_std_offset(), model.act_dim()) = dlog_std;
  // dvalues is n long; the critic's output gradient is 1 x n: the same contiguous memory.
  const ConstMatrixView<S> dv(dvalues.data(), 1, dvalues.size());
  mlp_backward(model.critic(), model.critic_theta(), ws.critic, dv, grad.data() + model.critic_offset());
}

template <class S>
ConstVectorView<S> mean_action(const ActorCritic<S>& model, ActorCriticWorkspace<S>& ws,
                               const ConstVectorRef<S>& obs) {
  forward_actor(model, ws, ConstMatrixView<S>(obs.data(), obs.size(), 1));
  return {ws.actor.output().data(), model.act_dim()};
}

template <class S>
S value(const ActorCritic<S>& model, ActorCriticWorkspace<S>& ws, const ConstVectorRef<S>& obs) {
  forward_critic(model, ws, ConstMatrixView<S>(obs.data(), obs.size(), 1));
  return ws.critic.output()(0, 0);
}

#define HJARL_NN_INSTANTIATE(S)                                                                                  \
  template class ActorCritic<S>;                                                                                 \
  template void forward(const ActorCritic<S>&, ActorCriticWorkspace<S>&, const ConstMatrixRef<S>&);              \
  template void forward_actor(const ActorCritic<S>&, ActorCriticWorkspace<S>&, const ConstMatrixRef<S>&);        \
  template void forward_critic(const ActorCritic<S>&, ActorCriticWorkspace<S>&, const ConstMatrixRef<S>&);       \
  template void backward(const ActorCritic<S>&, ActorCriticWorkspace<S>&, const ConstMatrixRef<S>&,              \
                         const ConstVectorRef<S>&, const ConstVectorRef<S>&, VectorRef<S>);                      \
  template ConstVectorView<S> mean_action(const ActorCritic<S>&, ActorCriticWorkspace<S>&, const ConstVectorRef<S>&); \
  template S value(const ActorCritic<S>&, ActorCriticWorkspace<S>&, const ConstVectorRef<S>&);
HJARL_NN_INSTANTIATE(float)
HJARL_NN_INSTANTIATE(double)
#undef HJARL_NN_INSTANTIATE

}  // namespace hjarl::nn
