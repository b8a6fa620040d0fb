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
  streams_at_reset_ = streams_;
  episode_actions_.resize(n_);
  episode_adversary_actions_.resize(n_);
  for (int i = 0; i < n_; ++i) {
    episode_actions_[i].reserve(static_cast<std::size_t>(s.max_steps) * act_dim_);
    if (!external_.empty()) episode_adversary_actions_[i].reserve(static_cast<std::size_t>(s.max_steps) * dist_dim_);
  }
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
  for (int i = 0; i < n_; ++i) start_episode(i);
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
    const auto a = actions.subspan(std::size_t(i) * act_dim_, act_dim_);
    const StepResult r = envs_[i]->step(a, obs.subspan(o, obs_dim_));
    episode_actions_[i].insert(episode_actions_[i].end(), a.begin(), a.end());
    if (!external_.empty()) {
      const auto d = std::span<const float>(adversary_actions_).subspan(std::size_t(i) * dist_dim_, dist_dim_);
      episode_adversary_actions_[i].insert(episode_adversary_actions_[i].end(), d.begin(), d.end());
    }
    returns_[i] += r.reward;
    rewards_[i] = static_cast<float>(r.reward);
    terminated_[i] = r.terminated;
    truncated_[i] = r.truncated;
    outcomes_[i] = r.info.outcome;
    std::copy_n(obs.begin() + o, obs_dim_, final_obs.begin() + o);
    if (r.terminated || r.truncated) {
      episodes_[i] = {returns_[i], envs_[i]->steps(), r.info.outcome, r.info.disturbance_level};
      ++finished_;
      start_episode(i);
    }
  }
}

void VectorEnvironment::start_episode(int i) {
  streams_at_reset_[i] = streams_[i];
  episode_actions_[i].clear();  // keeps the capacity
  episode_adversary_actions_[i].clear();
  returns_[i] = 0.0;
  envs_[i]->reset(streams_[i], std::span<float>(observations_).subspan(std::size_t(i) * obs_dim_, obs_dim_));
}

VectorEnvironmentState VectorEnvironment::save_state() const {
  if (!started_) throw std::logic_error("VectorEnvironment: save_state() before reset()");
  VectorEnvironmentState s;
  for (int i = 0; i < n_; ++i) s.streams_at_reset.push_back(streams_at_reset_[i].state());
  s.actions = episode_actions_;
  if (!external_.empty()) s.adversary_actions = episode_adversary_actions_;
  s.finished_episodes = finished_;
  return s;
}

void VectorEnvironment::restore_state(const VectorEnvironmentState& s) {
  const auto n = static_cast<std::size_t>(n_);
  if (s.streams_at_reset.size() != n || s.actions.size() != n || s.adversary_actions.size() != (external_.empty() ? 0 : n))
    throw std::invalid_argument("VectorEnvironment::restore_state: the state holds " +
                                std::to_string(s.streams_at_reset.size()) + " streams, " + std::to_string(s.actions.size()) +
                                " action lists and " + std::to_string(s.adversary_actions.size()) +
                                " adversary action lists; this one has " + std::to_string(n_) + " environments" +
                                (external_.empty() ? " and no external adversary" : " with external adversaries"));
  const std::size_t max_steps = static_cast<std::size_t>(spec().max_steps);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t steps = s.actions[i].size() / act_dim_;
    if (s.actions[i].size() % act_dim_ != 0 || steps >= max_steps ||
        (!external_.empty() && s.adversary_actions[i].size() != steps * dist_dim_))
      throw std::invalid_argument("VectorEnvironment::restore_state: environment " + std::to_string(i) + " has " +
                                  std::to_string(s.actions[i].size()) + " action entries (" + std::to_string(act_dim_) +
                                  " per step, fewer than " + std::to_string(max_steps) + " steps) and " +
                                  (external_.empty() ? std::string("no") : std::to_string(s.adversary_actions[i].size())) +
                                  " adversary action entries");
  }
  for (std::size_t i = 0; i < n; ++i) {
    streams_[i] = RandomStream::from_state(s.streams_at_reset[i]);
    start_episode(static_cast<int>(i));
    const std::span<float> obs = std::span<float>(observations_).subspan(i * obs_dim_, obs_dim_);
    const std::size_t steps = s.actions[i].size() / act_dim_;
    for (std::size_t k = 0; k < steps; ++k) {
      const auto a = std::span<const float>(s.actions[i]).subspan(k * act_dim_, act_dim_);
      if (!external_.empty()) {
        const auto d = std::span<const float>(s.adversary_actions[i]).subspan(k * dist_dim_, dist_dim_);
        external_[i]->set_action(d);
        episode_adversary_actions_[i].insert(episode_adversary_actions_[i].end(), d.begin(), d.end());
      }
      // A batched attacker finds no prefetched state here and queries its value function directly: same answer.
      const StepResult r = envs_[i]->step(a, obs);
      episode_actions_[i].insert(episode_actions_[i].end(), a.begin(), a.end());
      returns_[i] += r.reward;
      if (r.terminated || r.truncated)
        throw std::runtime_error("VectorEnvironment::restore_state: environment " + std::to_string(i) +
                                 "'s replayed episode ended at step " + std::to_string(k + 1) + " of " +
                                 std::to_string(steps) + ": the state was saved from another task or seed");
    }
  }
  final_observations_ = observations_;
  std::fill(rewards_.begin(), rewards_.end(), 0.0f);
  std::fill(terminated_.begin(), terminated_.end(), 0);
  std::fill(truncated_.begin(), truncated_.end(), 0);
  std::fill(outcomes_.begin(), outcomes_.end(), Outcome::running);
  finished_ = s.finished_episodes;
  started_ = true;
}

}  // namespace hjarl::sim
