#pragma once
// The learner: collects experience from any number of rollout workers through an ExperienceSource, keeps the
// batches of the current policy version only, runs one PPO update per full on-policy batch, and publishes the
// new weights (version + 1) and a statistics sample after every update. No DDS here: `hjarl train` wires it
// to in-process channels, hjarl-learner to DDS ones (channels.hpp).
//
// One update, read top to bottom as CleanRL's loop (update(), learner.cpp):
//   1. receive batches until num_envs x num_steps steps of version v are in (REFERENCE.md 4: the paper's game
//      runs 4 envs x 2048 steps). Batches of an older version are dropped and counted (stale_steps_dropped);
//      malformed ones, those of another run and those that would overfill the batch are dropped and counted too.
//   2. order the batches by (sender_id, batch_sequence), so the same experience gives the same buffer whatever
//      order the threads delivered it in, and lay them side by side as the T x E rollout buffer.
//   3. normalise observations with the statistics of version v (the ones the workers acted with; they travel
//      in the weights message), scale rewards, bootstrap V(s'_t) on truncation (gae.hpp), GAE, ppo_update.
//   4. merge the batch's raw observations into the running statistics (used from version v + 1 on).
//   5. publish weights v + 1 and stats.
//
// Checkpoints (save_checkpoint): a folder checkpoint_dir/update_<N>/ with the parameters, both Adam states,
// the normaliser statistics, the reward scaler, the shuffling engine's state, the counters and anything the
// caller adds (the in-process runner adds each worker's state); written under a temporary name, fsynced,
// renamed, and only then named by checkpoint_dir/latest (itself replaced by rename), so a crash leaves either
// the previous or the new checkpoint, never a torn one. resume() restores all of it: with the same seeds and
// worker count the continued run computes exactly what the uninterrupted one would have.
//
// RARL and RAP (REFERENCE.md 4; AdversaryConfig): besides the protagonist the learner keeps K adversary networks
// (RARL K = 1, RAP a population of K), published as roles adversary_role(k) with the protagonist's version. The
// adversary's action drives the task's ExternalDisturbance (the worker samples it from the same observation the
// protagonist reads) and its reward is -r (the protagonist's reward after reward_scale and normalisation, negated).
// Updates alternate: protagonist_updates updates train only the protagonist, then adversary_updates updates train
// only the adversaries (trains_protagonist()); the side not trained keeps its parameters and optimiser state bit
// for bit. In an adversary update adversary k runs PPO on the steps it acted in (RAP draws one adversary per
// episode, so those are the steps of its own episodes): its critic values every step of the T x E batch (the
// learner recomputes V_k(s_t), the batch does not carry it), GAE runs over the whole layout (episodes of other
// adversaries are separated from k's by their ends, whose flags stop GAE), and PPO takes k's samples only, with
// minibatches of about the configured size. Checkpoints add every adversary's parameters and both Adam states.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "hjarl/nn/actor_critic.hpp"
#include "hjarl/rl/channels.hpp"
#include "hjarl/rl/ppo.hpp"
#include "hjarl/rl/running_mean_std.hpp"

namespace hjarl::rl {

// The training algorithms of the paper; rarl and rap train adversary networks (AdversaryConfig).
inline constexpr std::string_view kAlgorithms[] = {"ppo", "ppo_random", "hjarl", "rarl", "rap"};

// The learned adversaries of RARL (count 1) and RAP (a population of count, REFERENCE.md 4: 2 in the authors' runs).
struct AdversaryConfig {
  int count = 0;                  // 0: no adversary (ppo, ppo_random, hjarl); rarl: 1; rap: >= 1
  nn::ActorCriticSpec network;    // obs_dim: the task's observation; act_dim: its disturbance dimension
  double log_std_init = 0.0;
  PpoConfig ppo;                  // the adversaries' PPO settings (read_train_config: the protagonist's, own rates)
  int protagonist_updates = 10;   // alternation: this many protagonist-only updates, then
  int adversary_updates = 10;     // this many adversary-only updates, and again (REFERENCE.md 4: 10 and 10)
  bool simultaneous = false;      // true: every update trains the protagonist and then every adversary on the same
                                  // batch (RAP's "all trained each iteration" read literally); the counts are unused
};

struct LearnerConfig {
  std::string algorithm = "ppo";     // one of kAlgorithms; names the run in stats, decides nothing here
  std::string run_id = "run";        // batches of another run are dropped
  std::string sender_id = "learner";
  std::uint64_t seed = 1;            // initial weights and minibatch shuffling
  std::int64_t num_envs = 1;         // E: environments over all workers
  std::int64_t num_steps = 2048;     // T: steps per environment per update
  std::int64_t total_steps = 1'000'000;  // the run makes floor(total_steps / (E T)) updates (CleanRL's num_iterations)
  nn::ActorCriticSpec network;       // obs_dim and act_dim are the task's
  double log_std_init = 0.0;         // CleanRL 0; the paper's quadrotor -0.5
  // Exploration schedule (off: NaN, the log-std is learned freely): after update u (1-based) of N the policy's
  // log-std is capped at log_std_ceiling(u) = log_std_init + (log_std_final - log_std_init) min(1, u / N), so the
  // noise the policy trains under falls linearly to exp(log_std_final) by the end (the gradient may still lower it).
  double log_std_final = std::numeric_limits<double>::quiet_NaN();
  PpoConfig ppo;
  AdversaryConfig adversary;            // rarl, rap
  bool normalize_observations = false;  // running mean/std of observations (travels with the weights)
  double observation_clip = 10.0;
  double reward_scale = 1.0;            // rewards are multiplied by this before the PPO update
  bool normalize_rewards = false;       // then divided by the running std of the discounted return (RewardScaler)
  std::int64_t checkpoint_every = 0;    // updates between checkpoints; 0: only when run() ends
  std::filesystem::path checkpoint_dir; // empty: no checkpoints
  int keep_checkpoints = 2;             // older update_<N> folders are removed
  std::vector<double> level_edges;      // bins of the HJ level histogram in stats; empty: no histogram
  std::chrono::milliseconds receive_timeout{200};  // how often a waiting learner checks its stop flag
  double worker_timeout_seconds = 30.0; // a worker counts as alive while its last batch is younger than this

  std::int64_t steps_per_update() const { return num_envs * num_steps; }
  std::int64_t num_updates() const { return total_steps / steps_per_update(); }
  // Whether update number `update` (0-based) trains the protagonist; otherwise it trains the adversaries. Always
  // true without adversaries.
  bool trains_protagonist(std::int64_t update) const {
    if (adversary.count == 0 || adversary.simultaneous) return true;
    return update % (adversary.protagonist_updates + adversary.adversary_updates) < adversary.protagonist_updates;
  }
  // Whether update number `update` trains the adversaries (never without adversaries).
  bool trains_adversaries(std::int64_t update) const {
    if (adversary.count == 0) return false;
    return adversary.simultaneous || !trains_protagonist(update);
  }
  // Throws std::invalid_argument naming the first field out of range.
  void validate() const;
  bool schedules_log_std() const { return !std::isnan(log_std_final); }
  // The cap on the log-std after `updates_done` updates (+inf when not scheduled).
  double log_std_ceiling(std::int64_t updates_done) const;
};

// What a checkpoint folder holds besides the learner's own files: named byte buffers (file name -> bytes).
using CheckpointExtras = std::map<std::string, nn::Bytes>;

class Learner {
 public:
  // Builds the networks (orthogonal initialisation from config.seed) and the optimisers.
  Learner(LearnerConfig config, WeightsPublisher& weights, ExperienceSource& experience, StatsSink& stats);

  // Restores a checkpoint: `path` is a checkpoint folder or a checkpoint_dir holding `latest`. The run's shape
  // (algorithm, seed, E, T, network, normalisation) must be the checkpoint's; throws std::runtime_error naming
  // the first difference or the unreadable file.
  void resume(const std::filesystem::path& path);
  // The extras of the checkpoint restored by resume() (e.g. the workers' states).
  const CheckpointExtras& resumed_extras() const { return resumed_extras_; }

  // Publishes the current weights as version(). Call once before workers need them (fresh or resumed).
  void publish_weights();
  // Asked while waiting for experience (every receive_timeout): true stops the wait.
  using StopPredicate = std::function<bool()>;
  // Steps 1-5 above. Returns false, without updating, when stop() turned true while waiting.
  bool update(const StopPredicate& stop = {});
  bool done() const { return update_ >= config_.num_updates(); }

  // publish_weights(), then update() until done() or stop(), with a checkpoint every checkpoint_every updates
  // and one at the end (when checkpoint_dir is set and an update was made). Returns the updates made in this call.
  std::int64_t run(const StopPredicate& stop = {});

  // Writes checkpoint_dir/update_<N> (N = updates()) as described above and returns its path. The extras
  // callback, when set, is asked for its buffers at that moment (with the version just published). A second call
  // for the same update (a stop right after a periodic checkpoint) returns the folder already written.
  std::filesystem::path save_checkpoint();
  void set_checkpoint_extras(std::function<CheckpointExtras(std::uint64_t version)> extras) {
    extras_ = std::move(extras);
  }

  const LearnerConfig& config() const { return config_; }
  const nn::ActorCritic<float>& model() const { return model_; }
  // The minibatch-shuffling engine (shared by every network's PPO), for tests that redo an update by hand.
  const std::mt19937_64& shuffle_engine() const { return rng_; }
  int num_adversaries() const { return static_cast<int>(adversaries_.size()); }
  const nn::ActorCritic<float>& adversary_model(int k) const { return adversaries_.at(static_cast<std::size_t>(k))->model; }
  const PpoOptimiser<float>& optimiser() const { return optimiser_; }
  const PpoOptimiser<float>& adversary_optimiser(int k) const {
    return adversaries_.at(static_cast<std::size_t>(k))->optimiser;
  }
  const RunningMeanStd& observation_statistics() const { return obs_rms_; }
  std::uint64_t version() const { return version_; }
  std::int64_t updates() const { return update_; }
  std::int64_t total_steps() const { return total_steps_; }
  std::uint64_t stale_steps_dropped() const { return stale_steps_dropped_; }
  std::uint64_t rejected_batches() const { return rejected_batches_; }
  std::uint64_t surplus_steps_dropped() const { return surplus_steps_dropped_; }
  const LearnerStatsData& last_stats() const { return last_stats_; }
  // The weights message of the current version (what publish_weights() sends).
  PolicyWeightsMessage weights_message() const;
  // Adversary k's weights message of the current version (role adversary_role(k)).
  PolicyWeightsMessage adversary_weights_message(int k) const;

 private:
  // Why a batch is not used; empty when it is usable.
  std::string reject_reason(const ExperienceBatchData& batch) const;
  void fill_buffer(const std::vector<ExperienceBatchData>& batches);
  // Adversary k's buffer from the protagonist's (filled) and the batches; its critic values every step.
  void fill_adversary_buffer(int k, const std::vector<ExperienceBatchData>& batches);
  // PPO on adversary k's own samples; appends its losses ("adversary/<k>/...") to `losses`.
  void update_adversary(int k, std::vector<NamedValue>& losses);
  void fill_stats(const PpoStats* ppo, std::vector<NamedValue> adversary_losses,
                  const std::vector<ExperienceBatchData>& batches, double wait_seconds, double update_seconds,
                  double lag_sum, std::int64_t lag_count, const LearningRates& rates);

  struct Adversary {
    Adversary(const AdversaryConfig& config, Index num_steps, Index num_envs, std::uint64_t seed);
    nn::ActorCritic<float> model;
    PpoOptimiser<float> optimiser;
    RolloutBuffer<float> buffer;     // T x E, every step (GAE over the whole layout)
    PpoWorkspace<float> workspace;   // for a batch of all T x E samples
    nn::ActorCriticWorkspace<float> critic_ws;
  };

  LearnerConfig config_;
  WeightsPublisher& weights_;
  ExperienceSource& experience_;
  StatsSink& stats_;

  nn::ActorCritic<float> model_;
  PpoOptimiser<float> optimiser_;
  RolloutBuffer<float> buffer_;
  PpoWorkspace<float> workspace_;
  nn::ActorCriticWorkspace<float> bootstrap_ws_;
  std::mt19937_64 rng_;
  RunningMeanStd obs_rms_;
  RewardScaler reward_scaler_;
  nn::Matrix<float> raw_obs_;  // the batch's raw observations (obs_dim x E T), for the statistics
  nn::Matrix<float> bootstrap_obs_;      // normalised observations whose value bootstraps a step (fill_buffer)
  std::vector<Index> bootstrap_cols_;    // the buffer column each bootstraps
  std::vector<std::int32_t> sample_adversary_;  // per buffer column: the adversary that acted (-1: none)
  std::vector<std::unique_ptr<Adversary>> adversaries_;

  std::uint64_t version_ = 0;
  std::int64_t update_ = 0;
  std::int64_t total_steps_ = 0;
  std::uint64_t stale_steps_dropped_ = 0;
  std::uint64_t rejected_batches_ = 0;
  std::uint64_t surplus_steps_dropped_ = 0;
  double elapsed_before_ = 0.0;  // seconds of training before this process (resumed runs)
  std::int64_t steps_at_start_ = 0;
  std::chrono::steady_clock::time_point started_;
  std::map<std::string, std::chrono::steady_clock::time_point> last_seen_;  // worker id -> last batch
  std::vector<EpisodeSummaryData> episodes_since_update_;
  LearnerStatsData last_stats_;
  std::function<CheckpointExtras(std::uint64_t)> extras_;
  std::int64_t last_checkpoint_update_ = -1;
  CheckpointExtras resumed_extras_;
};

// File helpers shared with the policy export: writes bytes to path through a temporary file, fsync and rename.
void write_file_atomically(const std::filesystem::path& path, nn::ByteView bytes);
nn::Bytes read_file(const std::filesystem::path& path);

}  // namespace hjarl::rl
