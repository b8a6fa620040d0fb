#include "hjarl/rl/channels.hpp"

#include <cmath>
#include <stdexcept>

namespace hjarl::rl {

std::string adversary_role(int k) { return "adversary/" + std::to_string(k); }

namespace {

template <class V>
std::string size_problem(const char* field, const V& v, std::size_t expected, const std::string& why) {
  if (v.size() == expected) return {};
  return std::string(field) + " has " + std::to_string(v.size()) + " entries, expected " + std::to_string(expected) +
         " (" + why + ")";
}

double find_named(const std::vector<NamedValue>& values, std::string_view name) {
  for (const auto& v : values) {
    if (v.name == name) return v.value;
  }
  return NAN;
}

}  // namespace

std::string ExperienceBatchData::check_shape() const {
  const std::size_t n = num_samples();
  const std::string counts = "env_count " + std::to_string(env_count) + " x steps " + std::to_string(steps);
  if (n == 0) return "empty batch (" + counts + ")";
  if (observation_dim == 0 || action_dim == 0) return "observation_dim and action_dim must be positive";
  for (const std::string& problem : {
           size_problem("observations", observations, n * observation_dim, counts + " x observation_dim"),
           size_problem("actions", actions, n * action_dim, counts + " x action_dim"),
           size_problem("log_probs", log_probs, n, counts),
           size_problem("rewards", rewards, n, counts),
           size_problem("values", values, n, counts),
           size_problem("terminated", terminated, n, counts),
           size_problem("truncated", truncated, n, counts),
           size_problem("last_observations", last_observations, std::size_t{env_count} * observation_dim,
                        "env_count x observation_dim"),
       }) {
    if (!problem.empty()) return problem;
  }
  if (adversary_actions.size() % n != 0) {
    return "adversary_actions has " + std::to_string(adversary_actions.size()) + " entries, not a multiple of " + counts;
  }
  if (!adversary_actions.empty() || !adversary_log_probs.empty()) {
    if (const std::string p = size_problem("adversary_log_probs", adversary_log_probs, n, counts); !p.empty()) return p;
    if (adversary_actions.empty()) return "adversary_log_probs without adversary_actions";
  }
  if (!adversary_indices.empty()) {
    if (const std::string p = size_problem("adversary_indices", adversary_indices, n, counts); !p.empty()) return p;
  }
  std::size_t truncations = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (terminated[i] > 1 || truncated[i] > 1) return "flag at sample " + std::to_string(i) + " is neither 0 nor 1";
    if (terminated[i] && truncated[i]) return "sample " + std::to_string(i) + " is both terminated and truncated";
    truncations += truncated[i];
  }
  return size_problem("bootstrap_observations", bootstrap_observations, truncations * observation_dim,
                      std::to_string(truncations) + " truncated steps x observation_dim");
}

double LearnerStatsData::outcome_rate(std::string_view name) const { return find_named(outcome_rates, name); }
double LearnerStatsData::loss(std::string_view name) const { return find_named(losses, name); }
double LearnerStatsData::timing(std::string_view name) const { return find_named(timings, name); }

// ---- InProcessWeights ----

void InProcessWeights::publish(const PolicyWeightsMessage& weights) {
  {
    std::lock_guard lock(mutex_);
    auto it = latest_.find(weights.role);
    if (it == latest_.end()) {
      latest_.emplace(weights.role, weights);
    } else if (weights.policy_version >= it->second.policy_version) {
      it->second = weights;
    }  // an older version never replaces a newer one (latest-wins)
  }
  changed_.notify_all();
}

bool InProcessWeights::wait_newer(std::string_view role, std::int64_t after_version, std::chrono::milliseconds timeout,
                                  PolicyWeightsMessage& out) {
  std::unique_lock lock(mutex_);
  const auto newer = [&]() -> const PolicyWeightsMessage* {
    const auto it = latest_.find(role);
    if (it == latest_.end()) return nullptr;
    if (after_version >= 0 && it->second.policy_version <= static_cast<std::uint64_t>(after_version)) return nullptr;
    return &it->second;
  };
  const PolicyWeightsMessage* found = nullptr;
  changed_.wait_for(lock, timeout, [&] { return closed_ || (found = newer()) != nullptr; });
  if (closed_ || found == nullptr) return false;
  out = *found;  // copy-assignment reuses out's capacity
  return true;
}

std::int64_t InProcessWeights::latest_version(std::string_view role) const {
  std::lock_guard lock(mutex_);
  const auto it = latest_.find(role);
  return it == latest_.end() ? -1 : static_cast<std::int64_t>(it->second.policy_version);
}

void InProcessWeights::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

// ---- InProcessExperienceQueue ----

InProcessExperienceQueue::InProcessExperienceQueue(std::size_t capacity) : capacity_(capacity) {
  if (capacity == 0) throw std::invalid_argument("InProcessExperienceQueue: capacity must be at least 1 batch");
}

bool InProcessExperienceQueue::send(ExperienceBatchData&& batch, std::chrono::milliseconds timeout) {
  {
    std::unique_lock lock(mutex_);
    if (!not_full_.wait_for(lock, timeout, [&] { return closed_ || queue_.size() < capacity_; })) return false;
    if (closed_) return false;
    queue_.push_back(std::move(batch));
  }
  not_empty_.notify_one();
  return true;
}

std::optional<ExperienceBatchData> InProcessExperienceQueue::receive(std::chrono::milliseconds timeout) {
  std::optional<ExperienceBatchData> out;
  {
    std::unique_lock lock(mutex_);
    if (!not_empty_.wait_for(lock, timeout, [&] { return closed_ || !queue_.empty(); })) return std::nullopt;
    if (queue_.empty()) return std::nullopt;  // closed and drained
    out.emplace(std::move(queue_.front()));
    queue_.pop_front();
  }
  not_full_.notify_one();
  return out;
}

std::size_t InProcessExperienceQueue::size() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

void InProcessExperienceQueue::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  not_empty_.notify_all();
  not_full_.notify_all();
}

}  // namespace hjarl::rl
