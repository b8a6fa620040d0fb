#include "hjarl/sim/vector_environment.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>
#include <string>

#include "hjarl/sim/hj_disturbance.hpp"
#include "hjarl/sim/quadrotor.hpp"

namespace hjarl::sim {

VectorEnvironment::VectorEnvironment(const TaskConfig& task, int num_envs, std::uint64_t first_env_index,
                                     ValueFunctionResolver resolver, VectorOptions options)
    : n_(num_envs), value_functions_(std::move(resolver)) {
  if (num_envs < 1) throw std::invalid_argument("VectorEnvironment: num_envs must be >= 1, got " + std::to_string(num_envs));
  const bool batch = options.batch_queries && task.disturbance.kind == DisturbanceKind::hj_attacker;
  const DisturbanceKind kind = task.disturbance.kind;
  const bool hj_levels =
      kind == DisturbanceKind::hj || kind == DisturbanceKind::hj_boltzmann || kind == DisturbanceKind::hj_uniform;
  // The quadrotor's HJ sources query at every physics step: batched through the quadrotor's step phases, one
  // batch per level (each level is its own value function, or its own disturbance level of a shared one).
  const bool lockstep = options.batch_queries && hj_levels && task.name == "quadrotor";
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
  if (lockstep) {
    const auto names = task.disturbance.value_function_names();
    const auto& levels = task.disturbance.levels;
    for (std::size_t j = 0; j < levels.size(); ++j) {
      const auto& source = value_functions_.get(names[task.disturbance.shared_value_function ? 0 : j],
                                                "task.disturbance.value_function");
      // Options are set below from the HJ source itself (the batch must ask what the source will ask).
      level_batches_.push_back(std::make_unique<QueryBatch>(source, n_));
    }
  }
  streams_.reserve(n_);
  for (int i = 0; i < n_; ++i) {
    envs_.push_back(make_environment(task, value_functions_));
    if (lockstep) {
      auto hj = make_hj_disturbance(task, [&](int level) -> hj::ValueFunctionSource& {
        return level_batches_[level]->view(i);
      });
      hj_.push_back(hj.get());
      sources_.push_back(std::move(hj));
    } else if (batch) {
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
  if (lockstep) {
    for (const auto& e : envs_) quadrotors_.push_back(static_cast<Quadrotor*>(e.get()));
    for (std::size_t j = 0; j < level_batches_.size(); ++j) level_batches_[j]->set_options(hj_[0]->query_options(int(j)));
    clamped_.assign(static_cast<std::size_t>(n_) * level_batches_.front()->state_dim(), 0.0);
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
  if (!quadrotors_.empty()) {
    step_in_lockstep();
    return;
  }
  for (int i = 0; i < n_; ++i) {
    const auto a = actions.subspan(std::size_t(i) * act_dim_, act_dim_);
    finish_env_step(i, envs_[i]->step(a, std::span<float>(observations_).subspan(std::size_t(i) * obs_dim_, obs_dim_)));
  }
}

// The quadrotors' control step, physics step by physics step across all envs: before each, every env whose step
// goes on hands the state its HJ source will ask about to the batch of its episode's level; one query per level
// in use; then every env advances (its source's query is answered from the batch).
void VectorEnvironment::step_in_lockstep() {
  const std::span<const float> actions(actions_);
  for (int i = 0; i < n_; ++i) quadrotors_[i]->begin_step(actions.subspan(std::size_t(i) * act_dim_, act_dim_));
  const std::size_t hd = static_cast<std::size_t>(level_batches_.front()->state_dim());
  for (bool pending = true; pending;) {
    pending = false;
    for (int i = 0; i < n_; ++i) {
      if (!quadrotors_[i]->physics_step_pending()) continue;
      pending = true;
      const std::span<double> x = std::span<double>(clamped_).subspan(std::size_t(i) * hd, hd);
      hj_[i]->clamped_state(quadrotors_[i]->pending_disturbance_query().state, x);
      level_batches_[hj_[i]->current_index()]->set_state(i, x);
    }
    if (!pending) break;
    for (const auto& b : level_batches_) b->run();
    for (int i = 0; i < n_; ++i)
      if (quadrotors_[i]->physics_step_pending()) quadrotors_[i]->physics_step();
  }
  for (int i = 0; i < n_; ++i)
    finish_env_step(i, quadrotors_[i]->end_step(std::span<float>(observations_).subspan(std::size_t(i) * obs_dim_, obs_dim_)));
}

void VectorEnvironment::finish_env_step(int i, const StepResult& r) {
  const std::size_t o = std::size_t(i) * obs_dim_;
  const auto a = std::span<const float>(actions_).subspan(std::size_t(i) * act_dim_, act_dim_);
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
  std::copy_n(observations_.begin() + o, obs_dim_, final_observations_.begin() + o);
  if (r.terminated || r.truncated) {
    episodes_[i] = {returns_[i], envs_[i]->steps(), r.info.outcome, r.info.disturbance_level};
    ++finished_;
    start_episode(i);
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
