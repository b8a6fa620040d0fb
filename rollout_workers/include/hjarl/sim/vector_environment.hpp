#pragma once
// N environments of one task stepped together, with contiguous env-major float buffers and auto-reset: what a
// rollout worker runs and a learner's batch is made of.
//
//   VectorEnvironment venv(task, 64, worker_id * 64, resolver);
//   venv.reset();                                   // every env draws its first state
//   loop:
//     policy(venv.observations()) -> venv.actions()         (N x action_dim)
//     adversary(venv.observations()) -> venv.adversary_actions()   (kind external only; N x disturbance_dim)
//     venv.step();
//     venv.rewards(), terminated(), truncated(), final_observations(), episodes()
//
// Environment i draws from RandomStream::for_stream(task.seed, first_env_index + i) for its whole life (episode
// after episode), so a worker's envs never share a stream and any machine can reproduce any env from the seed.
//
// After step(), for env i:
//   final_observations()[i]  the observation the action led to (the last one of a finished episode: bootstrap
//                            V of it on truncation, REFERENCE.md 4); for a running env a copy of observations()[i]
//   observations()[i]        the observation the next action is taken from: the reset observation of a new
//                            episode when env i's episode ended in this step
//   rewards()[i], terminated()[i], truncated()[i], outcomes()[i] of this step
//   episodes()[i]            valid where terminated or truncated: the finished episode's return (the sum of its
//                            rewards, accumulated in double), length, outcome and disturbance level
//
// Value-function queries (QueryBatch), so that a remote source costs one round trip per batch instead of one per
// environment:
//   hj_attacker (games): each value function (SIG: 1v1 and 1v0; Dubins: 1v0) is queried once per step for all N
//     environments: the attacker's value-function state is the leading part of the game state, known before the step.
//   hj, hj_boltzmann, hj_uniform (quadrotor): the environments are stepped physics step by physics step in lockstep
//     (Quadrotor::begin_step / physics_step / end_step) and each physics step sends one query per disturbance level
//     in use (the envs of one level together): a level is its own value function (or its own disturbance set),
//     and ValueFunctionSource::query asks one function with one set of options, so hj costs one query per
//     physics step and hj_boltzmann over 21 levels at most min(N, 21).
//   Every other source asks nothing, or per environment (an HJ source on another task than the quadrotor).
// Batched answers are the single answers bit for bit (tests: a VectorEnvironment reproduces independent single
// environments); a query a batch did not foresee goes to the source directly (QueryBatch::misses).
//
// step() allocates nothing after warm-up (the first steps size the sources' query buffers). After step() throws
// (e.g. a remote query timed out) the environments may be mid-step: reset() or restore_state() before going on.
//
// Checkpoints: save_state() / restore_state() (VectorEnvironmentState): streams plus the current episodes' actions,
// replayed on restore; this is why each env keeps its episode's actions (max_steps x action_dim floats).
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "hjarl/sim/environment.hpp"
#include "hjarl/sim/external_disturbance.hpp"
#include "hjarl/sim/query_batch.hpp"
#include "hjarl/sim/task_config.hpp"

namespace hjarl::sim {

class HjDisturbance;
class Quadrotor;

struct EpisodeSummary {
  double episode_return = 0.0;
  int length = 0;
  Outcome outcome = Outcome::running;
  double disturbance_level = NAN;
};

// Everything needed to continue a VectorEnvironment bit for bit in a fresh one of the same task, size and first
// env index (a checkpoint): per environment, its stream as it was just before the current episode's reset and
// the actions (and external adversary actions) taken since. restore_state() replays them. Diagnostics counters
// of the sources (attacker rule counts, clamp counts, batch hits) are not part of it.
struct VectorEnvironmentState {
  std::vector<std::array<std::uint64_t, 4>> streams_at_reset;  // per env: RandomStream::state()
  std::vector<std::vector<float>> actions;                     // per env: steps x action_dim, this episode
  std::vector<std::vector<float>> adversary_actions;           // per env: steps x disturbance_dim (external), or empty
  std::int64_t finished_episodes = 0;
};

struct VectorOptions {
  // Batch the value-function queries across the environments (see above); false: every source queries alone.
  bool batch_queries = true;
};

class VectorEnvironment {
 public:
  VectorEnvironment(const TaskConfig& task, int num_envs, std::uint64_t first_env_index, ValueFunctionResolver resolver,
                    VectorOptions options = {});
  VectorEnvironment(const VectorEnvironment&) = delete;
  VectorEnvironment& operator=(const VectorEnvironment&) = delete;

  int size() const { return n_; }
  const EnvSpec& spec() const { return envs_.front()->spec(); }
  int observation_dim() const { return obs_dim_; }
  int action_dim() const { return act_dim_; }
  int disturbance_dim() const { return dist_dim_; }

  // Starts a new episode in every environment (streams continue: no episode is replayed).
  void reset();
  // One control step of every environment, then auto-reset of those whose episode ended. Throws
  // std::logic_error before reset().
  void step();

  std::span<float> actions() { return actions_; }
  // External adversary actions in [-1, 1] (kind external; empty otherwise), held for this step.
  std::span<float> adversary_actions() { return adversary_actions_; }
  std::span<const float> observations() const { return observations_; }
  // The adversary's observation is the environment's observation (DisturbanceSpec::observation_dim).
  std::span<const float> adversary_observations() const { return observations_; }
  std::span<const float> final_observations() const { return final_observations_; }
  std::span<const float> rewards() const { return rewards_; }
  std::span<const std::uint8_t> terminated() const { return terminated_; }
  std::span<const std::uint8_t> truncated() const { return truncated_; }
  std::span<const Outcome> outcomes() const { return outcomes_; }
  std::span<const EpisodeSummary> episodes() const { return episodes_; }
  // Episodes finished since construction.
  std::int64_t finished_episodes() const { return finished_; }

  // After reset(): the state of every environment (allocates: not for the stepping loop).
  VectorEnvironmentState save_state() const;
  // Rebuilds every environment's current episode by replaying it, as if this VectorEnvironment had run like the
  // one saved. Throws std::invalid_argument when the shape does not fit (env count, action sizes, episodes longer
  // than the horizon) and std::runtime_error when a replayed episode ends early (the state is of another task or
  // seed). The observations are those the saved one would show; the step outputs are cleared.
  void restore_state(const VectorEnvironmentState& state);

  Environment& env(int i) { return *envs_.at(i); }
  DisturbanceSource& disturbance(int i) { return *sources_.at(i); }
  // The batches of the game attackers' queries (empty when not batched).
  const std::vector<std::unique_ptr<QueryBatch>>& query_batches() const { return batches_; }
  // The quadrotor's per-level batches of its HJ source (empty when not batched).
  const std::vector<std::unique_ptr<QueryBatch>>& level_batches() const { return level_batches_; }

 private:
  void start_episode(int i);
  void step_in_lockstep();
  void finish_env_step(int i, const StepResult& r);

  int n_;
  int obs_dim_ = 0, act_dim_ = 0, dist_dim_ = 0;
  ValueFunctionCache value_functions_;
  std::vector<std::unique_ptr<QueryBatch>> batches_;
  std::vector<std::unique_ptr<Environment>> envs_;
  std::vector<std::unique_ptr<DisturbanceSource>> sources_;
  // Quadrotor with an HJ source: one batch per level, the envs as Quadrotor (their step phases) and their sources.
  std::vector<std::unique_ptr<QueryBatch>> level_batches_;
  std::vector<Quadrotor*> quadrotors_;
  std::vector<HjDisturbance*> hj_;
  std::vector<double> clamped_;  // N x 6: the states handed to the level batches
  std::vector<ExternalDisturbance*> external_;  // sources_ as ExternalDisturbance (kind external), else empty
  std::vector<RandomStream> streams_;
  std::vector<RandomStream> streams_at_reset_;  // each env's stream before its current episode's reset
  // This episode's actions per env (capacity max_steps x dim, reserved: appending allocates nothing).
  std::vector<std::vector<float>> episode_actions_, episode_adversary_actions_;
  std::vector<float> actions_, adversary_actions_, observations_, final_observations_, rewards_;
  std::vector<std::uint8_t> terminated_, truncated_;
  std::vector<Outcome> outcomes_;
  std::vector<EpisodeSummary> episodes_;
  std::vector<double> returns_;  // running episode returns
  std::int64_t finished_ = 0;
  bool started_ = false;
};

}  // namespace hjarl::sim
