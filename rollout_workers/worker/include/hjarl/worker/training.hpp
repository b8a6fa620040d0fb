#pragma once
// `hjarl train` as a library: one experiment's YAML read into typed structs, and the all-in-one run (the learner
// and W rollout workers as threads of one process, over the in-process channels of channels.hpp), the
// deterministic evaluation of a policy, and the policy export. The executable (learner/app) only parses the
// command line and prints.
//
// Configuration (configs/train/*.yaml), every key typed and checked, unknown keys are errors:
//   run:        name, seed, total_steps, workers, output_dir, overwrite, checkpoint_every, keep_checkpoints, queue_capacity,
//               value_function_dir (results/value_functions), solve_config (configs/sig_game.yaml, named in the
//               error when a value function is missing), resend_after_seconds
//   algorithm:  ppo | ppo_random | hjarl | rarl | rap (decides the default disturbance: none, random, the task's HJ
//               one, external for rarl and rap)
//   task:       hjarl_sim's task section (task_config.hpp) without `seed` (run.seed is the one seed); without a
//               disturbance section the algorithm's default is used
//   rollout:    num_envs (over all workers; a multiple of run.workers), num_steps
//   policy:     actor_hidden, critic_hidden, activation (tanh | relu), log_std_init, log_std_final (a falling cap on
//               the log-std, rl::LearnerConfig::log_std_final), normalize_observations,
//               observation_clip, normalize_rewards, reward_scale
//   ppo:        PpoConfig's fields by their names (learning_rate, ..., target_kl_factor, adam_eps)
//   adversary:  rarl and rap only (rl::AdversaryConfig): count (rap, default 2; rarl 1), protagonist_updates (10),
//               adversary_updates (10), simultaneous (false: alternate), actor_hidden, critic_hidden, log_std_init (default: the policy's),
//               learning_rate, critic_learning_rate (default: ppo's)
//   evaluation: episodes (0: none), seed (the deterministic policy against the training task's disturbance)
//   stats:      level_edges
#include <atomic>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "hjarl/common/config.hpp"
#include "hjarl/rl/learner.hpp"
#include "hjarl/sim/task_config.hpp"

namespace hjarl::worker {

struct EvaluationConfig {
  int episodes = 0;
  std::uint64_t seed = 12345;  // against the training task's disturbance, from streams of this seed
};

struct TrainConfig {
  std::string name = "run";
  int workers = 1;
  std::filesystem::path output_dir;   // checkpoints/, stats.jsonl, policy/
  bool overwrite = false;             // a fresh run into an output_dir holding checkpoints: false refuses, true clears them
  std::size_t queue_capacity = 0;     // experience batches; 0: 2 x workers
  double resend_after_seconds = 0.0;
  std::string value_function_dir = "results/value_functions";
  std::string solve_config = "configs/sig_game.yaml";
  rl::LearnerConfig learner;          // network dims filled from the task
  sim::TaskConfig task;
  EvaluationConfig evaluation;

  int envs_per_worker() const { return static_cast<int>(learner.num_envs / workers); }
};

// Reads the whole document (after the caller applied --set overrides) and checks that every key was used.
// Throws config::ConfigError naming the key.
TrainConfig read_train_config(const config::Document& doc);

struct EvaluationEpisode {
  std::vector<double> initial_state;  // Environment::state() after the reset (e.g. xA, yA, xD, yD)
  double episode_return = 0;
  int length = 0;
  std::string outcome;
};

struct EvaluationResult {
  int episodes = 0;
  double return_mean = 0, return_std = 0, length_mean = 0;
  std::vector<rl::NamedValue> outcome_rates;
  std::vector<EvaluationEpisode> per_episode;  // in order, so starts can be labelled afterwards (e.g. by HJ value)
};

// Deterministic evaluation: the mean action mu(s) (observations normalised with `obs_rms` when given), episodes
// one after another in one environment drawing from RandomStream::for_stream(seed, 0). With `adversaries` (RARL,
// RAP; task disturbance external) episode i is played against adversary i mod K's mean action; without them an
// external disturbance stays 0 (the game's attacker stands still).
EvaluationResult evaluate_policy(const sim::TaskConfig& task, sim::ValueFunctionResolver resolver,
                                 const nn::ActorCritic<float>& model, const rl::RunningMeanStd* obs_rms,
                                 double observation_clip, int episodes, std::uint64_t seed,
                                 const std::vector<const nn::ActorCritic<float>*>& adversaries = {});

// Writes dir/policy.hjnn (hjarl_nn parameters), dir/observation_normalizer.hjnn (when normalising) and
// dir/manifest.json (task, dims, action bounds, version, steps, files), each atomically; with adversaries (rarl,
// rap) also dir/adversaries/<k>/{policy.hjnn, manifest.json}.
void export_policy(const std::filesystem::path& dir, const TrainConfig& config, const rl::Learner& learner);

struct TrainResult {
  std::filesystem::path checkpoint;  // the last checkpoint folder
  std::filesystem::path stats_log;   // JSON lines, one LearnerStats per update
  std::filesystem::path policy_dir;
  rl::LearnerStatsData last_stats;
  std::optional<EvaluationResult> evaluation;
  std::filesystem::path evaluation_log;  // evaluation.jsonl: one line per episode (start state, return, outcome)
  double wall_seconds = 0;
  std::int64_t updates = 0;          // made by this call
  // Of this call: seconds the workers spent acting and stepping environments (summed over workers), and
  // seconds the learner spent building buffers and running PPO (the sum of the stats' update_seconds).
  double sampling_seconds = 0;
  double update_seconds = 0;
};

// The learner on the calling thread and config.workers worker threads; stops early when *stop turns true
// (then checkpoints). A fresh run (no `resume`) into an output_dir that already holds checkpoints is refused
// unless config.overwrite, which removes them first (a second run's checkpoints must not mix with the first's). `resume`: a checkpoint folder or directory (Learner::resume), whose worker states are
// restored too. `progress` (optional) receives every stats sample besides the JSON-lines log.
TrainResult train_in_process(const TrainConfig& config, const std::optional<std::filesystem::path>& resume,
                             rl::StatsSink* progress, const std::atomic<bool>* stop);

// One stats sample as a JSON object (the log line).
std::string stats_to_json_line(const rl::LearnerStatsData& stats);

// stats.jsonl: one stats_to_json_line per update; `append` continues a resumed run's file.
class JsonLinesStatsSink final : public rl::StatsSink {
 public:
  JsonLinesStatsSink(const std::filesystem::path& path, bool append);
  void publish(const rl::LearnerStatsData& stats) override;

 private:
  std::ofstream out_;
};

}  // namespace hjarl::worker
