#pragma once
// The rollout worker's core: weights in, experience out (channels.hpp), no DDS. Given the task, its worker
// index and the run seed it builds its environments (hjarl_sim's make_environment / make_disturbance), follows
// the learner's weight updates (load_parameters in place: no allocation), acts with the Gaussian policy, and
// sends one batch of num_steps steps per environment tagged with the policy version that acted.
//
// Per batch, for t = 0 .. T-1 (all environments at once through one batched forward pass):
//   z_t = normalise(s_t) with the statistics of the acting weights; mu, V = networks(z_t)
//   a_t = mu + sigma eps, eps ~ N(0, I);  log pi(a_t | s_t) (gaussian.hpp);  step every environment with a_t
//   an environment whose episode ended is reset at once; a truncated step keeps s'_t as its bootstrap
//   observation (the learner bootstraps V(s'_t): REFERENCE.md 4), and every finished episode is summarised.
// The batch holds RAW observations: the learner normalises them with the same version's statistics and
// merges them into its running statistics.
//
// Environment k of the run (k = worker_index x envs_per_worker + e) draws from RandomStream::for_stream(run_seed,
// k) for its whole life, as VectorEnvironment does, so the experience depends only on the seed and the weights.
//
// Why not VectorEnvironment: a checkpoint must restore every environment mid-episode, bit for bit, and neither
// Environment nor the disturbance sources expose their state. This loop makes the state reproducible instead:
// per environment it keeps the stream as it was just before the current episode's reset and the actions taken
// since; restoring replays them (save_state / restore_state). VectorEnvironment could take over once it can
// save and restore its environments.
//
// Learned adversaries (RARL, RAP; task disturbance kind `external`): the worker also follows the weights of roles
// adversary_role(0 .. K-1) (at least the protagonist's version) and, each step, samples adversary k's action
// a_adv ~ N(mu_k(z_t), sigma_k) from the same normalised observation, sets it on the environment's
// ExternalDisturbance (which clips it to [-1, 1]^k and scales it to the task's bound: the game's attacker
// velocity) and records a_adv, log pi_k(a_adv | s_t) and k in the batch. Which adversary acts is drawn per
// episode, uniformly over the K, from the environment's own stream right after its reset (RARL: always 0, no
// draw), so the draw is reproducible and replays with the episode.
//
// Synchronous mode (wait_for_new_weights, the default): after a batch the worker waits for a newer version
// before acting again, so every batch is on-policy and a run is reproducible from its seed; a worker that waits
// longer than resend_after_seconds (when > 0) acts again with the weights it has (the learner then counts that
// batch as stale if it already moved on) — how a worker keeps going when the learner is gone.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "hjarl/nn/actor_critic.hpp"
#include "hjarl/rl/channels.hpp"
#include "hjarl/rl/running_mean_std.hpp"
#include "hjarl/sim/environment.hpp"
#include "hjarl/sim/external_disturbance.hpp"
#include "hjarl/sim/random.hpp"
#include "hjarl/sim/task_config.hpp"

namespace hjarl::worker {

struct RolloutWorkerConfig {
  int worker_index = 0;
  int num_envs = 1;                 // environments of this worker
  int num_steps = 2048;             // T, steps per environment per batch
  std::uint64_t run_seed = 0;       // environment streams and action noise
  std::string run_id = "run";
  double observation_clip = 10.0;   // as the learner's (LearnerConfig::observation_clip)
  bool wait_for_new_weights = true; // synchronous on-policy mode (see above)
  double resend_after_seconds = 0;  // > 0: act again with the old weights after waiting this long
  std::chrono::milliseconds poll{100};          // how often blocked calls check the stop flag
  std::chrono::milliseconds send_timeout{100};  // per attempt; the worker retries until sent or stopped
  int adversaries = 0;              // K learned adversaries (task disturbance `external`); 0 there means 1

  std::string sender_id() const { return "worker/" + std::to_string(worker_index); }
  // The run-wide index of this worker's environment e (its random stream).
  std::uint64_t env_index(int e) const {
    return static_cast<std::uint64_t>(worker_index) * static_cast<std::uint64_t>(num_envs) + static_cast<std::uint64_t>(e);
  }
};

class RolloutWorker {
 public:
  // Builds num_envs environments of `task` (its seed is replaced by config.run_seed) and resets them.
  // Value functions come through `resolver` (hjarl_sim's ValueFunctionResolver); one cache per worker.
  RolloutWorker(RolloutWorkerConfig config, const sim::TaskConfig& task, sim::ValueFunctionResolver resolver,
                rl::WeightsSubscriber& weights, rl::ExperienceSink& experience);

  const RolloutWorkerConfig& config() const { return config_; }
  const sim::EnvSpec& spec() const { return envs_.front().env->spec(); }
  // -1 before the first weights.
  std::int64_t policy_version() const { return version_; }
  int num_adversaries() const { return num_adversaries_; }
  // The adversary acting in environment e's current episode (-1 without adversaries).
  int episode_adversary(int e) const { return envs_.at(static_cast<std::size_t>(e)).adversary; }
  // Adversary k's networks once weights arrived (nullptr before).
  const nn::ActorCritic<float>* adversary_model(int k) const { return adversary_models_.at(static_cast<std::size_t>(k)).get(); }
  std::uint64_t batches_sent() const { return batch_sequence_; }
  // Seconds spent in collect() (acting and stepping the environments) since construction.
  double sampling_seconds() const { return sampling_seconds_.load(); }

  // Takes weights newer than the current ones, waiting up to `timeout`; true when new weights are in use.
  // Refused weights (another run, another architecture, NaN or infinite parameters) are logged and skipped.
  bool follow_weights(std::chrono::milliseconds timeout);
  // One batch of num_steps steps per environment with the current weights (call follow_weights first).
  void collect(rl::ExperienceBatchData& batch);

  // The loop: follow weights, collect, send, until *stop (checked at every poll interval).
  void run(const std::atomic<bool>& stop);

  // The worker's state at this moment, bytes (streams, episode replays, action noise, counters), and its restore
  // (before run(): the environments are rebuilt by replaying their current episodes). Throws std::runtime_error
  // on a corrupt buffer or one of another shape (env count, task dimensions).
  nn::Bytes save_state() const;
  void restore_state(nn::ByteView bytes);
  // The state as it was when the batch of `version` began (run() keeps it at the start of every batch), waiting
  // up to `timeout` for the worker to reach that version; nullopt on timeout. For checkpoints.
  std::optional<nn::Bytes> state_at_version(std::uint64_t version, std::chrono::milliseconds timeout);

 private:
  struct Slot {
    std::unique_ptr<sim::Environment> env;
    std::unique_ptr<sim::DisturbanceSource> disturbance;
    sim::RandomStream stream;           // the environment's stream, as it is now
    sim::RandomStream stream_at_reset;  // as it was just before the current episode's reset
    std::vector<float> episode_actions; // actions since that reset (the replay)
    sim::ExternalDisturbance* external = nullptr;  // the learned adversary's hook (kind external)
    int adversary = -1;                 // which adversary acts this episode
    std::vector<float> episode_adversary_actions;  // its actions since the reset (the replay)
    double episode_return = 0.0;
    std::uint32_t episode_length = 0;
    std::vector<float> obs;             // s_t, raw
  };
  void start_episode(Slot& slot);
  bool accept(const rl::PolicyWeightsMessage& weights);
  // Loads `w` into `model` (building it on first use), checking run, dimensions and finiteness; on failure
  // restores `accepted` and returns why (empty on success).
  std::string load_weights(const rl::PolicyWeightsMessage& w, std::unique_ptr<nn::ActorCritic<float>>& model,
                           nn::Bytes& accepted, int act_dim);

  RolloutWorkerConfig config_;
  sim::TaskConfig task_;
  sim::ValueFunctionCache value_functions_;
  rl::WeightsSubscriber& weights_;
  rl::ExperienceSink& experience_;
  std::vector<Slot> envs_;
  int obs_dim_ = 0, act_dim_ = 0;

  std::unique_ptr<nn::ActorCritic<float>> model_;
  nn::ActorCriticWorkspace<float> ws_;
  rl::RunningMeanStd obs_rms_;
  bool normalise_ = false;
  rl::PolicyWeightsMessage incoming_;  // reused: receiving weights allocates nothing once sized
  nn::Bytes accepted_parameters_;  // the parameters in use, to fall back to when a load fails
  std::int64_t version_ = -1;
  std::int64_t refused_version_ = -1;  // the newest version refused: not asked for again
  std::mt19937_64 noise_;              // action noise eps
  std::uint64_t batch_sequence_ = 0;
  bool pending_ = false;               // incoming_ holds a protagonist version waiting for its adversaries

  int num_adversaries_ = 0, adv_dim_ = 0;
  std::vector<std::unique_ptr<nn::ActorCritic<float>>> adversary_models_;
  std::vector<nn::ActorCriticWorkspace<float>> adversary_ws_;
  std::vector<rl::PolicyWeightsMessage> adversary_incoming_;
  std::vector<nn::Bytes> adversary_accepted_;
  nn::Matrix<float> adversary_actions_;  // adv_dim x E
  std::vector<nn::Vector<float>> adversary_log_probs_;  // per adversary, E (columns of other adversaries unused)
  std::atomic<double> sampling_seconds_{0.0};

  // Per-step buffers (obs_dim x E, act_dim x E, E).
  nn::Matrix<float> z_, actions_;
  nn::Vector<float> log_probs_;
  std::vector<std::vector<float>> bootstrap_;  // per environment, this batch's truncation observations

  std::mutex snapshot_mutex_;
  std::condition_variable snapshot_changed_;
  std::int64_t snapshot_version_ = -1;
  nn::Bytes snapshot_;
};

// The run's resolver of value-function names over files `<dir>/<name>.npy`: each file is loaded once per
// process (shared by every worker) and every call returns a new LocalValueFunction over it (one per worker
// thread: they are not safe for concurrent queries). A missing file throws a message that names it and says
// how to make it (`hjarl-solver solve -c <solve_config>`).
sim::ValueFunctionResolver file_value_function_resolver(const std::string& dir, const std::string& solve_config);

}  // namespace hjarl::worker
