#pragma once
// The few interfaces the learner and the rollout workers talk through (Sample Factory's and Acme's split:
// ParameterSource / TrajectorySink): weights go out, experience comes in, statistics go to whoever watches.
//
//   learner --WeightsPublisher--> (latest per role) --WeightsSubscriber--> workers
//   workers --ExperienceSink--> (bounded queue) --ExperienceSource--> learner
//   learner --StatsSink--> logs, progress line, hjarl-monitor
//
// The messages are plain structs carrying exactly the fields of the wire types in
// idl/hjarl/hjarl/msg/{PolicyWeights,ExperienceBatch,LearnerStats}.idl (same names, same layouts), so a DDS
// implementation of these interfaces maps them 1:1. The in-process implementations below are what `hjarl train`
// wires together in one process; they are thread-safe and every blocking call takes a timeout.
//
// Semantics every implementation keeps:
//  * weights are latest-wins per role ("protagonist", "adversary/<k>"): a subscriber sees the newest version
//    published for the role and never an older one after a newer one (DDS: transient-local, keep-last 1);
//  * experience is a bounded FIFO: send() blocks while the queue is full and gives up after its timeout
//    (DDS: reliable, keep-all with resource limits), receive() blocks until a batch arrives or its timeout;
//  * close() wakes every blocked call; calls after close() return at once (false / nullopt).
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hjarl/nn/serialisation.hpp"

namespace hjarl::rl {

inline constexpr std::uint16_t kChannelSchemaVersion = 1;
inline constexpr std::string_view kProtagonistRole = "protagonist";
// "adversary/<k>": the role of adversary k (RARL: 0; RAP: 0..K-1).
std::string adversary_role(int k);

// PolicyWeights.idl.
struct PolicyWeightsMessage {
  std::uint16_t schema_version = kChannelSchemaVersion;
  std::string sender_id;
  std::string run_id;                 // workers ignore weights of another run
  std::uint64_t policy_version = 0;   // increases by one per update
  std::string role{kProtagonistRole};
  nn::Bytes parameters;               // hjarl_nn flat buffer (save_parameters)
  nn::Bytes observation_normalizer;   // save_running_mean_std, empty when not normalising
};

// ExperienceBatch.idl's EpisodeSummary.
struct EpisodeSummaryData {
  double episode_return = 0.0;
  std::uint32_t length = 0;
  std::string outcome;                // sim::outcome_name: "captured", "attacker_arrived", "time_limit", "crashed"
  double disturbance_level = -1.0;    // HJ level of the episode, -1 when none (the wire type is NaN-free)
  std::int32_t adversary_index = -1;  // RAP population member, -1 when none
};

// ExperienceBatch.idl: a worker's on-policy steps, environment-major (env e, step t at index e * steps + t).
struct ExperienceBatchData {
  std::uint16_t schema_version = kChannelSchemaVersion;
  std::string sender_id;              // the worker id, e.g. "worker/3"
  std::string run_id;
  std::uint64_t policy_version = 0;   // of the weights that acted
  std::uint64_t batch_sequence = 0;   // per worker, from 0, to count what was lost
  std::uint32_t env_count = 0;
  std::uint32_t steps = 0;            // per environment
  std::uint32_t observation_dim = 0;
  std::uint32_t action_dim = 0;
  std::vector<float> observations;    // env_count x steps x observation_dim: raw s_t (before normalisation)
  std::vector<float> actions;         // env_count x steps x action_dim: the sampled a_t (before the env clips)
  std::vector<float> log_probs;       // env_count x steps: log pi(a_t | s_t) of the acting weights
  std::vector<float> rewards;         // env_count x steps: raw r_t
  std::vector<float> values;          // env_count x steps: the acting critic's V(s_t)
  std::vector<std::uint8_t> terminated;  // env_count x steps
  std::vector<std::uint8_t> truncated;   // env_count x steps
  std::vector<float> bootstrap_observations;  // one raw s'_t per truncated step, env-major order, for V(s_T)
  std::vector<float> last_observations;       // env_count x observation_dim: where each environment goes on
  std::int32_t adversary_index = -1;          // which adversary acted (RARL 0, RAP k) when one adversary acted in
                                              // every step; -1 when none or, with adversary_indices, when several did
  std::vector<float> adversary_actions;       // env_count x steps x adversary action dim, when an adversary learns:
                                              // the sampled action in [-1, 1]^k before ExternalDisturbance clips it
  std::vector<float> adversary_log_probs;     // env_count x steps: log pi_adv(a_adv,t | s_t) of the acting adversary
  // env_count x steps: the adversary that acted in each step (RAP draws one per episode); empty: adversary_index
  // acted in every step. Not in the IDL yet: over DDS only single-adversary batches (RARL) travel.
  std::vector<std::int32_t> adversary_indices;
  std::vector<EpisodeSummaryData> episodes;   // episodes that ended inside this batch

  std::size_t num_samples() const { return static_cast<std::size_t>(env_count) * steps; }
  // The adversary that acted in sample i (adversary_indices[i], else adversary_index).
  std::int32_t adversary_at(std::size_t i) const { return adversary_indices.empty() ? adversary_index : adversary_indices[i]; }
  // Empty when every array has the size the counts imply and the flags are 0/1; otherwise what is wrong,
  // e.g. "log_probs has 7 entries, expected 8 (env_count 2 x steps 4)".
  std::string check_shape() const;
};

// LearnerStats.idl's NamedValue.
struct NamedValue {
  std::string name;
  double value = 0.0;
  bool operator==(const NamedValue&) const = default;
};

// LearnerStats.idl, plus `timings` (seconds of the phases of the update, see learner.hpp), which the IDL
// does not carry yet.
struct LearnerStatsData {
  std::uint16_t schema_version = kChannelSchemaVersion;
  std::string sender_id;
  std::string run_id;
  std::string algorithm;              // "ppo" | "ppo_random" | "hjarl" | "rarl" | "rap"
  std::uint64_t update = 0;
  std::uint64_t policy_version = 0;
  std::uint64_t total_steps = 0;
  std::uint64_t target_steps = 0;
  double steps_per_second = 0.0;
  double elapsed_seconds = 0.0;
  double episode_return_mean = 0.0;   // NaN when no episode ended since the last update
  double episode_length_mean = 0.0;
  std::uint64_t episodes = 0;         // episodes that ended since the last update
  std::vector<NamedValue> outcome_rates;  // fraction of those episodes per outcome name
  std::vector<NamedValue> losses;         // policy_loss, value_loss, entropy, approx_kl, clip_fraction, ...
  std::vector<double> level_edges;        // histogram of the HJ levels of those episodes
  std::vector<std::uint64_t> level_counts;  // level_edges.size() - 1 bins
  double policy_lag_mean = 0.0;           // versions between acting and learning, over the batches received
  std::uint64_t stale_steps_dropped = 0;  // since the start of the run
  std::uint32_t workers_alive = 0;
  std::vector<NamedValue> timings;        // not in the IDL yet: wait_seconds, update_seconds, ...

  // The named value, or NaN.
  double outcome_rate(std::string_view name) const;
  double loss(std::string_view name) const;
  double timing(std::string_view name) const;
};

class WeightsPublisher {
 public:
  virtual ~WeightsPublisher() = default;
  // Replaces the role's latest weights (a publish of an older version than the latest is ignored).
  virtual void publish(const PolicyWeightsMessage& weights) = 0;
};

class WeightsSubscriber {
 public:
  virtual ~WeightsSubscriber() = default;
  // Waits up to `timeout` for weights of `role` with policy_version > after_version (after_version = -1: any),
  // copies them into `out` (reusing out's buffers: no allocation once they have the size) and returns true;
  // false on timeout or after close().
  virtual bool wait_newer(std::string_view role, std::int64_t after_version, std::chrono::milliseconds timeout,
                          PolicyWeightsMessage& out) = 0;
};

class ExperienceSink {
 public:
  virtual ~ExperienceSink() = default;
  // Queues the batch; false when the queue stayed full for `timeout` (the batch is then not sent) or after close().
  virtual bool send(ExperienceBatchData&& batch, std::chrono::milliseconds timeout) = 0;
};

class ExperienceSource {
 public:
  virtual ~ExperienceSource() = default;
  // The oldest queued batch, waiting up to `timeout`; nullopt on timeout or once closed and drained.
  virtual std::optional<ExperienceBatchData> receive(std::chrono::milliseconds timeout) = 0;
};

class StatsSink {
 public:
  virtual ~StatsSink() = default;
  virtual void publish(const LearnerStatsData& stats) = 0;
};

// ---- in-process implementations ----

// Latest-wins weights per role.
class InProcessWeights final : public WeightsPublisher, public WeightsSubscriber {
 public:
  void publish(const PolicyWeightsMessage& weights) override;
  bool wait_newer(std::string_view role, std::int64_t after_version, std::chrono::milliseconds timeout,
                  PolicyWeightsMessage& out) override;
  // The latest version of role, or -1 when none was published.
  std::int64_t latest_version(std::string_view role) const;
  void close();

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::map<std::string, PolicyWeightsMessage, std::less<>> latest_;
  bool closed_ = false;
};

// Bounded FIFO of experience batches.
class InProcessExperienceQueue final : public ExperienceSink, public ExperienceSource {
 public:
  // capacity >= 1 batches; throws std::invalid_argument otherwise.
  explicit InProcessExperienceQueue(std::size_t capacity);
  bool send(ExperienceBatchData&& batch, std::chrono::milliseconds timeout) override;
  std::optional<ExperienceBatchData> receive(std::chrono::milliseconds timeout) override;
  std::size_t size() const;
  std::size_t capacity() const { return capacity_; }
  // Wakes every waiter; queued batches can still be received, new ones are refused.
  void close();

 private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_, not_full_;
  std::deque<ExperienceBatchData> queue_;
  bool closed_ = false;
};

// Forwards every sample to several sinks (a log file and the progress line).
class FanOutStatsSink final : public StatsSink {
 public:
  explicit FanOutStatsSink(std::vector<StatsSink*> sinks) : sinks_(std::move(sinks)) {}
  void publish(const LearnerStatsData& stats) override {
    for (StatsSink* sink : sinks_) sink->publish(stats);
  }

 private:
  std::vector<StatsSink*> sinks_;
};

// ---- fakes for tests ----

// Keeps every sample (thread-safe).
class RecordingStatsSink final : public StatsSink {
 public:
  void publish(const LearnerStatsData& stats) override {
    std::lock_guard lock(mutex_);
    samples_.push_back(stats);
  }
  std::vector<LearnerStatsData> samples() const {
    std::lock_guard lock(mutex_);
    return samples_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<LearnerStatsData> samples_;
};

// Keeps every published weights message in order (thread-safe).
class RecordingWeightsPublisher final : public WeightsPublisher {
 public:
  void publish(const PolicyWeightsMessage& weights) override {
    std::lock_guard lock(mutex_);
    published_.push_back(weights);
  }
  std::vector<PolicyWeightsMessage> published() const {
    std::lock_guard lock(mutex_);
    return published_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<PolicyWeightsMessage> published_;
};

// Keeps every batch sent (never full).
class RecordingExperienceSink final : public ExperienceSink {
 public:
  bool send(ExperienceBatchData&& batch, std::chrono::milliseconds) override {
    std::lock_guard lock(mutex_);
    batches_.push_back(std::move(batch));
    return true;
  }
  std::vector<ExperienceBatchData> batches() const {
    std::lock_guard lock(mutex_);
    return batches_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<ExperienceBatchData> batches_;
};

}  // namespace hjarl::rl
