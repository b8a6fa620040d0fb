#include "hjarl/sim/vector_environment.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>
#include <string>

namespace hjarl::sim {

VectorEnvironment::VectorEnvironment(const TaskConfig& task, int num_envs, std::uint64_t first_env_index,
                                     ValueFunctionResolver resolver, VectorOptions options)
    : n_(num_envs), value_functions_(std::move(resolver)) {
  if (num_envs < 1) throw std::invalid_argument("VectorEnvironment: num_envs must be >= 1, got " + std::to_string(num_envs));
  const bool batch = options.batch_queries && task.disturbance.kind == DisturbanceKind::hj_attacker;
  // One batch per value function the attackers ask, each attacker given its slot's view.
  std::map<std::string, QueryBatch*, std::less<>> batch_of;
  if (batch) {
    for (const auto& name : task.disturbance.value_function_names()) {
      if (batch_of.count(name)) continue;
      const char* key = name == task.disturbance.value_function_1v1 ? "task.disturbance.value_function_1v1"
                                                                    : "task.disturbance.value_function_1v0";
      batches_.push_back(std::make_unique<QueryBatch>(value_functions_.get(name, key), n_));
      batch_of[name] = batches_.back().get();
    }
  }
  streams_.reserve(n_);
  for (int i = 0; i < n_; ++i) {
    envs_.push_back(make_environment(task));
    if (batch) {
      sources_.push_back(make_disturbance(task, [&](const std::string& name, std::string_view) -> hj::ValueFunctionSource& {
        return batch_of.at(name)->view(i);
      }));
    } else {
      sources_.push_back(make_disturbance(task, value_functions_));
    }
    envs_.back()->set_disturbance(sources_.back().get());
    if (task.disturbance.kind == DisturbanceKind::external)
      external_.push_back(static_cast<ExternalDisturbance*>(sources_.back().get()));
    streams_.push_back(RandomStream::for_stream(task.seed, first_env_index + static_cast<std::uint64_t>(i)));
  }
  const EnvSpec& s = envs_.front()->spec();
  obs_dim_ = s.observation.dim();
  act_dim_ = s.action.dim();
  dist_dim_ = s.adversary.disturbance.dim();
  actions_.assign(static_cast<std::size_t>(n_) * act_dim_, 0.0f);
  if (!external_.empty()) adversary_actions_.assign(static_cast<std::size_t>(n_) * dist_dim_, 0.0f);
  observations_.assign(static_cast<std::size_t>(n_) * obs_dim_, 0.0f);
  final_observations_ = observations_;
  rewards_.assign(n_, 0.0f);
  terminated_.assign(n_, 0);
  truncated_.assign(n_, 0);
  outcomes_.assign(n_, Outcome::running);
  episodes_.assign(n_, EpisodeSummary{});
  returns_.assign(n_, 0.0);
}

void VectorEnvironment::reset() {
  for (int i = 0; i < n_; ++i) {
    envs_[i]->reset(streams_[i], std::span<float>(observations_).subspan(std::size_t(i) * obs_dim_, obs_dim_));
    returns_[i] = 0.0;
  }
  final_observations_ = observations_;  // same size: no allocation
  std::fill(terminated_.begin(), terminated_.end(), 0);
  std::fill(truncated_.begin(), truncated_.end(), 0);
  std::fill(outcomes_.begin(), outcomes_.end(), Outcome::running);
  started_ = true;
}

void VectorEnvironment::step() {
  if (!started_) throw std::logic_error("VectorEnvironment: step() before reset()");
  // The game attacker asks its value functions about the state the step starts from: gather every env's.
  for (const auto& b : batches_) {
    for (int i = 0; i < n_; ++i) b->set_state(i, envs_[i]->state());
    b->run();
  }
  for (std::size_t i = 0; i < external_.size(); ++i)
    external_[i]->set_action(std::span<const float>(adversary_actions_).subspan(i * dist_dim_, dist_dim_));
  const std::span<const float> actions(actions_);
  const std::span<float> obs(observations_), final_obs(final_observations_);
  for (int i = 0; i < n_; ++i) {
    const std::size_t o = std::size_t(i) * obs_dim_;
    const StepResult r = envs_[i]->step(actions.subspan(std::size_t(i) * act_dim_, act_dim_), obs.subspan(o, obs_dim_));
    returns_[i] += r.reward;
    rewards_[i] = static_cast<float>(r.reward);
    terminated_[i] = r.terminated;
    truncated_[i] = r.truncated;
    outcomes_[i] = r.info.outcome;
    std::copy_n(obs.begin() + o, obs_dim_, final_obs.begin() + o);
    if (r.terminated || r.truncated) {
      episodes_[i] = {returns_[i], envs_[i]->steps(), r.info.outcome, r.info.disturbance_level};
      ++finished_;
      returns_[i] = 0.0;
      envs_[i]->reset(streams_[i], obs.subspan(o, obs_dim_));
    }
  }
}

}  // namespace hjarl::sim
