#include "hjarl/rl/learner.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <nlohmann/json.hpp>

#include "hjarl/nn/init.hpp"
#include "hjarl/nn/serialisation.hpp"

namespace hjarl::rl {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// ---- files ----

namespace {

[[noreturn]] void fail_io(const std::string& what, const fs::path& path) {
  throw std::runtime_error(what + " " + path.string() + ": " + std::strerror(errno));
}

void fsync_path(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) fail_io("cannot open", path);
  ::fsync(fd);
  ::close(fd);
}

void write_file_synced(const fs::path& path, nn::ByteView bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) fail_io("cannot create", path);
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      ::close(fd);
      fail_io("cannot write", path);
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail_io("cannot fsync", path);
  }
  ::close(fd);
}

nn::ByteView as_bytes(const std::string& s) { return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}; }

std::string checkpoint_name(std::int64_t update) {
  char name[32];
  std::snprintf(name, sizeof(name), "update_%08lld", static_cast<long long>(update));
  return name;
}

// The run's shape: what must agree between a checkpoint and the run resuming it.
nlohmann::json run_shape(const LearnerConfig& c) {
  return {{"algorithm", c.algorithm},
          {"seed", c.seed},
          {"num_envs", c.num_envs},
          {"num_steps", c.num_steps},
          {"obs_dim", c.network.obs_dim},
          {"act_dim", c.network.act_dim},
          {"actor_hidden", c.network.actor_hidden},
          {"critic_hidden", c.network.critic_hidden},
          {"normalize_observations", c.normalize_observations},
          {"normalize_rewards", c.normalize_rewards}};
}

// The adversaries' part of the shape, only when there are adversaries (so PPO checkpoints keep their shape).
void add_adversary_shape(const LearnerConfig& c, nlohmann::json& shape) {
  if (c.adversary.count == 0) return;
  shape["adversaries"] = c.adversary.count;
  shape["adversary_act_dim"] = c.adversary.network.act_dim;
  shape["adversary_actor_hidden"] = c.adversary.network.actor_hidden;
  shape["adversary_critic_hidden"] = c.adversary.network.critic_hidden;
  shape["protagonist_updates"] = c.adversary.protagonist_updates;
  shape["adversary_updates"] = c.adversary.adversary_updates;
  if (c.adversary.simultaneous) shape["adversary_simultaneous"] = true;  // absent: alternating (older checkpoints)
}

std::string adversary_file(int k, const char* what) { return "adversary_" + std::to_string(k) + "_" + what + ".hjnn"; }

// Adversary k's initialisation engine: its own, so the protagonist's initial weights and shuffling are PPO's.
std::uint64_t adversary_seed(std::uint64_t seed, int k) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * static_cast<std::uint64_t>(k + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

void write_file_atomically(const fs::path& path, nn::ByteView bytes) {
  const fs::path tmp = path.string() + ".tmp";
  write_file_synced(tmp, bytes);
  fs::rename(tmp, path);
  fsync_path(path.parent_path().empty() ? fs::path(".") : path.parent_path(), true);
}

nn::Bytes read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  return nn::Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// ---- config ----

void LearnerConfig::validate() const {
  const auto require = [](bool ok, const std::string& field, const std::string& what) {
    if (!ok) throw std::invalid_argument("LearnerConfig." + field + ": " + what);
  };
  require(std::find(std::begin(kAlgorithms), std::end(kAlgorithms), algorithm) != std::end(kAlgorithms), "algorithm",
          "expected ppo, ppo_random, hjarl, rarl or rap, got \"" + algorithm + "\"");
  const bool learned = algorithm == "rarl" || algorithm == "rap";
  if (algorithm == "rarl") require(adversary.count == 1, "adversary.count", "rarl trains exactly one adversary");
  if (algorithm == "rap") require(adversary.count >= 1 && adversary.count <= 1024, "adversary.count", "rap needs 1..1024 adversaries");
  if (!learned) require(adversary.count == 0, "adversary.count", "only rarl and rap train adversaries");
  if (learned) {
    require(adversary.network.obs_dim == network.obs_dim, "adversary.network.obs_dim",
            "the adversary reads the protagonist's observation (" + std::to_string(network.obs_dim) + ")");
    require(adversary.network.act_dim >= 1, "adversary.network.act_dim", "must be positive (the disturbance dimension)");
    require(adversary.protagonist_updates >= 1, "adversary.protagonist_updates", "must be at least 1");
    require(adversary.adversary_updates >= 1, "adversary.adversary_updates", "must be at least 1");
    require(std::isfinite(adversary.log_std_init), "adversary.log_std_init", "must be finite");
    adversary.ppo.validate();
  }
  require(num_envs >= 1, "num_envs", "must be at least 1");
  require(num_steps >= 1, "num_steps", "must be at least 1");
  require(total_steps >= num_envs * num_steps, "total_steps",
          "must be at least one update's num_envs x num_steps = " + std::to_string(num_envs * num_steps));
  require(network.obs_dim >= 1 && network.act_dim >= 1, "network", "obs_dim and act_dim must be positive");
  require(std::isfinite(log_std_init), "log_std_init", "must be finite");
  require(std::isnan(log_std_final) || (std::isfinite(log_std_final) && log_std_final <= log_std_init), "log_std_final",
          "must be finite and <= log_std_init (or unset)");
  require(observation_clip > 0, "observation_clip", "must be positive");
  require(reward_scale > 0 && std::isfinite(reward_scale), "reward_scale", "must be positive and finite");
  require(checkpoint_every >= 0, "checkpoint_every", "must be >= 0");
  require(keep_checkpoints >= 1, "keep_checkpoints", "must be at least 1");
  require(std::is_sorted(level_edges.begin(), level_edges.end()) && level_edges.size() != 1, "level_edges",
          "must be empty or at least two increasing edges");
  require(worker_timeout_seconds > 0, "worker_timeout_seconds", "must be positive");
  ppo.validate();
}

// ---- learner ----

Learner::Learner(LearnerConfig config, WeightsPublisher& weights, ExperienceSource& experience, StatsSink& stats)
    : config_((config.validate(), std::move(config))),
      weights_(weights),
      experience_(experience),
      stats_(stats),
      model_(config_.network),
      optimiser_(model_, config_.ppo),
      buffer_(config_.network.obs_dim, config_.network.act_dim, config_.num_steps, config_.num_envs),
      workspace_(model_, config_.steps_per_update(), config_.ppo.minibatch_size(config_.steps_per_update())),
      rng_(config_.seed),
      obs_rms_(config_.network.obs_dim),
      reward_scaler_(config_.num_envs, config_.ppo.gamma),
      raw_obs_(config_.network.obs_dim, config_.steps_per_update()),
      sample_adversary_(static_cast<std::size_t>(config_.steps_per_update()), -1),
      started_(Clock::now()) {
  nn::orthogonal_init(model_, rng_, config_.log_std_init);
  for (int k = 0; k < config_.adversary.count; ++k) {
    adversaries_.push_back(std::make_unique<Adversary>(config_.adversary, config_.num_steps, config_.num_envs,
                                                       adversary_seed(config_.seed, k)));
  }
}

Learner::Adversary::Adversary(const AdversaryConfig& c, Index num_steps, Index num_envs, std::uint64_t seed)
    : model(c.network),
      optimiser(model, c.ppo),
      buffer(c.network.obs_dim, c.network.act_dim, num_steps, num_envs),
      workspace(model, num_steps * num_envs, c.ppo.minibatch_size(num_steps * num_envs)),
      critic_ws(model, num_steps * num_envs) {
  std::mt19937_64 init(seed);
  nn::orthogonal_init(model, init, c.log_std_init);
}

PolicyWeightsMessage Learner::weights_message() const {
  PolicyWeightsMessage m;
  m.sender_id = config_.sender_id;
  m.run_id = config_.run_id;
  m.policy_version = version_;
  m.role = std::string(kProtagonistRole);
  m.parameters = nn::save_parameters(model_);
  if (config_.normalize_observations) m.observation_normalizer = save_running_mean_std(obs_rms_);
  return m;
}

PolicyWeightsMessage Learner::adversary_weights_message(int k) const {
  PolicyWeightsMessage m;
  m.sender_id = config_.sender_id;
  m.run_id = config_.run_id;
  m.policy_version = version_;
  m.role = adversary_role(k);
  m.parameters = nn::save_parameters(adversary_model(k));
  // The adversary reads the protagonist's observation, normalised with the same statistics.
  if (config_.normalize_observations) m.observation_normalizer = save_running_mean_std(obs_rms_);
  return m;
}

void Learner::publish_weights() {
  // Adversaries first: a worker that sees protagonist version v finds the adversaries of v already there.
  for (int k = 0; k < num_adversaries(); ++k) weights_.publish(adversary_weights_message(k));
  weights_.publish(weights_message());
}

std::string Learner::reject_reason(const ExperienceBatchData& b) const {
  if (b.run_id != config_.run_id) return "run_id \"" + b.run_id + "\" is not this run's \"" + config_.run_id + "\"";
  if (b.observation_dim != config_.network.obs_dim || b.action_dim != config_.network.act_dim) {
    return "observation/action dims " + std::to_string(b.observation_dim) + "/" + std::to_string(b.action_dim) +
           ", expected " + std::to_string(config_.network.obs_dim) + "/" + std::to_string(config_.network.act_dim);
  }
  if (b.steps != static_cast<std::uint32_t>(config_.num_steps)) {
    return "steps " + std::to_string(b.steps) + " per environment, expected num_steps " +
           std::to_string(config_.num_steps);
  }
  if (b.policy_version > version_) {
    return "policy_version " + std::to_string(b.policy_version) + " is newer than the learner's " +
           std::to_string(version_);
  }
  if (std::string shape = b.check_shape(); !shape.empty()) return shape;
  if (!adversaries_.empty()) {
    const std::size_t n = b.num_samples();
    const auto adv_dim = static_cast<std::size_t>(config_.adversary.network.act_dim);
    if (b.adversary_actions.size() != n * adv_dim) {
      return "adversary_actions has " + std::to_string(b.adversary_actions.size()) + " entries, expected " +
             std::to_string(n * adv_dim) + " (samples x adversary action dim " + std::to_string(adv_dim) + ")";
    }
    if (num_adversaries() > 1 && b.adversary_indices.empty()) {
      // A RAP batch names each step's adversary; without them every step would be credited to one adversary.
      return "no adversary_indices: a run with " + std::to_string(num_adversaries()) +
             " adversaries needs each step's adversary (worker with RolloutWorkerConfig::adversaries unset?)";
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::int32_t k = b.adversary_at(i);
      if (k < 0 || k >= num_adversaries()) {
        return "sample " + std::to_string(i) + " names adversary " + std::to_string(k) + ", the run has " +
               std::to_string(num_adversaries());
      }
    }
  }
  return {};
}

bool Learner::update(const StopPredicate& stop) {
  const auto wait_start = Clock::now();
  const std::int64_t needed = config_.steps_per_update();
  std::vector<ExperienceBatchData> batches;
  std::int64_t collected = 0;
  double lag_sum = 0;
  std::int64_t lag_count = 0;
  // 1. Collect one full on-policy batch.
  while (collected < needed) {
    if (stop && stop()) return false;
    std::optional<ExperienceBatchData> received = experience_.receive(config_.receive_timeout);
    if (!received) continue;
    ExperienceBatchData& b = *received;
    if (const std::string why = reject_reason(b); !why.empty()) {
      ++rejected_batches_;
      continue;
    }
    last_seen_[b.sender_id] = Clock::now();
    lag_sum += static_cast<double>(version_ - b.policy_version);
    ++lag_count;
    episodes_since_update_.insert(episodes_since_update_.end(), b.episodes.begin(), b.episodes.end());
    const auto n = static_cast<std::int64_t>(b.num_samples());
    if (b.policy_version != version_) {
      stale_steps_dropped_ += static_cast<std::uint64_t>(n);  // acted with an older policy: off-policy for PPO
      continue;
    }
    if (collected + n > needed) {
      surplus_steps_dropped_ += static_cast<std::uint64_t>(n);  // more workers than the batch has room for
      continue;
    }
    collected += n;
    batches.push_back(std::move(b));
  }
  const double wait_seconds = std::chrono::duration<double>(Clock::now() - wait_start).count();

  // 2.-3. Buffer, GAE, PPO.
  const auto update_start = Clock::now();
  std::sort(batches.begin(), batches.end(), [](const ExperienceBatchData& a, const ExperienceBatchData& b) {
    return a.sender_id != b.sender_id ? a.sender_id < b.sender_id : a.batch_sequence < b.batch_sequence;
  });
  fill_buffer(batches);
  const LearningRates rates = learning_rates(config_.ppo, update_ + 1, config_.num_updates());
  // RARL/RAP alternate: the side not trained in this update stays frozen (parameters and Adam state untouched).
  std::optional<PpoStats> ppo;
  std::vector<NamedValue> adversary_losses;
  if (config_.trains_protagonist(update_)) {
    buffer_.compute_advantages(config_.ppo.gamma, config_.ppo.gae_lambda);
    ppo = ppo_update(model_, optimiser_, buffer_, config_.ppo, rates, rng_, workspace_);
    if (config_.schedules_log_std()) {
      const auto cap = static_cast<float>(config_.log_std_ceiling(update_ + 1));
      auto log_std = model_.log_std();
      for (Index i = 0; i < log_std.size(); ++i) log_std[i] = std::min(log_std[i], cap);
    }
  }
  if (config_.trains_adversaries(update_)) {
    for (int k = 0; k < num_adversaries(); ++k) {
      fill_adversary_buffer(k, batches);
      update_adversary(k, adversary_losses);
    }
  }
  // 4. The statistics learn from this batch after the update, so version v + 1 acts with them.
  if (config_.normalize_observations) obs_rms_.update(raw_obs_);
  const double update_seconds = std::chrono::duration<double>(Clock::now() - update_start).count();

  // 5. Publish.
  ++update_;
  ++version_;
  total_steps_ += needed;
  publish_weights();
  fill_stats(ppo ? &*ppo : nullptr, std::move(adversary_losses), batches, wait_seconds, update_seconds, lag_sum,
             lag_count, rates);
  stats_.publish(last_stats_);
  return true;
}

double LearnerConfig::log_std_ceiling(std::int64_t updates_done) const {
  if (!schedules_log_std()) return std::numeric_limits<double>::infinity();
  const double frac = std::min(1.0, static_cast<double>(updates_done) / static_cast<double>(std::max<std::int64_t>(1, num_updates())));
  return log_std_init + (log_std_final - log_std_init) * frac;
}

void Learner::fill_buffer(const std::vector<ExperienceBatchData>& batches) {
  const Index E = config_.num_envs, T = config_.num_steps;
  const Index obs_dim = config_.network.obs_dim, act_dim = config_.network.act_dim;
  // Observations whose value bootstraps a step: truncated steps' s'_t and each environment's s_T.
  struct Bootstrap {
    Index column;
    const float* obs;
  };
  std::vector<Bootstrap> bootstraps;
  Index env_offset = 0;
  for (const ExperienceBatchData& b : batches) {
    std::size_t next_bootstrap = 0;
    for (Index e = 0; e < static_cast<Index>(b.env_count); ++e) {
      const Index env = env_offset + e;
      for (Index t = 0; t < T; ++t) {
        const std::size_t src = static_cast<std::size_t>(e * T + t);  // environment-major in the batch
        const Index col = t * E + env;                                // time-major in the buffer
        for (Index i = 0; i < obs_dim; ++i) raw_obs_(i, col) = b.observations[src * obs_dim + i];
        for (Index i = 0; i < act_dim; ++i) buffer_.actions(i, col) = b.actions[src * act_dim + i];
        buffer_.log_probs[col] = b.log_probs[src];
        buffer_.values[col] = b.values[src];
        buffer_.rewards[col] = static_cast<float>(b.rewards[src] * config_.reward_scale);
        buffer_.terminated[static_cast<std::size_t>(col)] = b.terminated[src];
        buffer_.truncated[static_cast<std::size_t>(col)] = b.truncated[src];
        sample_adversary_[static_cast<std::size_t>(col)] = adversaries_.empty() ? -1 : b.adversary_at(src);
        if (b.truncated[src]) {
          bootstraps.push_back({col, b.bootstrap_observations.data() + next_bootstrap * obs_dim});
          ++next_bootstrap;
        } else if (t + 1 < T) {
          buffer_.next_values[col] = b.values[src + 1];  // V(s_{t+1}); unused when terminated
        } else {
          bootstraps.push_back({col, b.last_observations.data() + e * obs_dim});
        }
      }
    }
    env_offset += b.env_count;
  }
  // Every observation the networks see is normalised with version v's statistics, as the workers did.
  buffer_.obs = raw_obs_;
  if (config_.normalize_observations) obs_rms_.normalise(buffer_.obs, config_.observation_clip);
  bootstrap_cols_.clear();
  if (!bootstraps.empty()) {
    nn::Matrix<float>& obs = bootstrap_obs_;
    obs.resize(obs_dim, static_cast<Index>(bootstraps.size()));
    for (std::size_t k = 0; k < bootstraps.size(); ++k) {
      for (Index i = 0; i < obs_dim; ++i) obs(i, static_cast<Index>(k)) = bootstraps[k].obs[i];
      bootstrap_cols_.push_back(bootstraps[k].column);
    }
    if (config_.normalize_observations) obs_rms_.normalise(obs, config_.observation_clip);
    if (bootstrap_ws_.critic.max_batch < obs.cols()) bootstrap_ws_ = nn::ActorCriticWorkspace<float>(model_, obs.cols());
    nn::forward_critic(model_, bootstrap_ws_, obs);
    const auto v = bootstrap_ws_.values();
    for (std::size_t k = 0; k < bootstraps.size(); ++k) buffer_.next_values[bootstraps[k].column] = v[static_cast<Index>(k)];
  }
  if (config_.normalize_rewards) {
    // Time order per environment: row t of the T x E layout is one step of every environment.
    nn::Vector<float> row(E);
    std::vector<std::uint8_t> ended(static_cast<std::size_t>(E));
    for (Index t = 0; t < T; ++t) {
      for (Index e = 0; e < E; ++e) {
        row[e] = buffer_.rewards[t * E + e];
        const auto col = static_cast<std::size_t>(t * E + e);
        ended[static_cast<std::size_t>(e)] = buffer_.terminated[col] | buffer_.truncated[col];
      }
      reward_scaler_.scale(row, ended);
      for (Index e = 0; e < E; ++e) buffer_.rewards[t * E + e] = row[e];
    }
  }
}

void Learner::fill_adversary_buffer(int k, const std::vector<ExperienceBatchData>& batches) {
  Adversary& a = *adversaries_[static_cast<std::size_t>(k)];
  RolloutBuffer<float>& buf = a.buffer;
  const Index E = config_.num_envs, T = config_.num_steps;
  const Index adv_dim = config_.adversary.network.act_dim;
  buf.obs = buffer_.obs;  // the protagonist's observation, normalised as the workers did
  Index env_offset = 0;
  for (const ExperienceBatchData& b : batches) {
    for (Index e = 0; e < static_cast<Index>(b.env_count); ++e) {
      for (Index t = 0; t < T; ++t) {
        const std::size_t src = static_cast<std::size_t>(e * T + t);
        const Index col = t * E + env_offset + e;
        for (Index i = 0; i < adv_dim; ++i) buf.actions(i, col) = b.adversary_actions[src * adv_dim + i];
        buf.log_probs[col] = b.adversary_log_probs[src];
      }
    }
    env_offset += b.env_count;
  }
  // Reward -r: the protagonist's reward as PPO sees it (scaled, normalised), negated.
  buf.rewards = -buffer_.rewards;
  buf.terminated = buffer_.terminated;
  buf.truncated = buffer_.truncated;
  // V_k(s_t) of every step, V_k(s'_t) where the protagonist bootstraps, V_k(s_{t+1}) elsewhere.
  nn::forward_critic(a.model, a.critic_ws, buf.obs);
  buf.values = a.critic_ws.values();
  for (Index col = 0; col + E < buf.size(); ++col) buf.next_values[col] = buf.values[col + E];
  if (!bootstrap_cols_.empty()) {
    nn::forward_critic(a.model, a.critic_ws, bootstrap_obs_);
    const auto v = a.critic_ws.values();
    for (std::size_t j = 0; j < bootstrap_cols_.size(); ++j) buf.next_values[bootstrap_cols_[j]] = v[static_cast<Index>(j)];
  }
  buf.compute_advantages(config_.adversary.ppo.gamma, config_.adversary.ppo.gae_lambda);
}

void Learner::update_adversary(int k, std::vector<NamedValue>& losses) {
  Adversary& a = *adversaries_[static_cast<std::size_t>(k)];
  const std::string prefix = adversary_role(k) + "/";
  std::vector<Index> own;
  for (Index col = 0; col < a.buffer.size(); ++col) {
    if (sample_adversary_[static_cast<std::size_t>(col)] == k) own.push_back(col);
  }
  losses.push_back({prefix + "samples", static_cast<double>(own.size())});
  if (own.empty()) return;  // no episode of this adversary in the batch
  const LearningRates rates = learning_rates(config_.adversary.ppo, update_ + 1, config_.num_updates());
  PpoStats ppo;
  if (static_cast<Index>(own.size()) == a.buffer.size()) {
    ppo = ppo_update(a.model, a.optimiser, a.buffer, config_.adversary.ppo, rates, rng_, a.workspace);
  } else {
    // Its own samples only, compacted; minibatches of about the configured size.
    const auto n = static_cast<Index>(own.size());
    RolloutBuffer<float> mine(a.buffer.obs.rows(), a.buffer.actions.rows(), n, 1);
    for (Index j = 0; j < n; ++j) {
      const Index col = own[static_cast<std::size_t>(j)];
      mine.obs.col(j) = a.buffer.obs.col(col);
      mine.actions.col(j) = a.buffer.actions.col(col);
      mine.log_probs[j] = a.buffer.log_probs[col];
      mine.values[j] = a.buffer.values[col];
      mine.rewards[j] = a.buffer.rewards[col];
      mine.next_values[j] = a.buffer.next_values[col];
      mine.terminated[static_cast<std::size_t>(j)] = a.buffer.terminated[static_cast<std::size_t>(col)];
      mine.truncated[static_cast<std::size_t>(j)] = a.buffer.truncated[static_cast<std::size_t>(col)];
      mine.advantages[j] = a.buffer.advantages[col];
      mine.returns[j] = a.buffer.returns[col];
    }
    PpoConfig pc = config_.adversary.ppo;
    const double full = static_cast<double>(a.buffer.size());
    pc.num_minibatches = std::max(1, static_cast<int>(std::lround(pc.num_minibatches * static_cast<double>(n) / full)));
    PpoWorkspace<float> ws(a.model, n, pc.minibatch_size(n));
    ppo = ppo_update(a.model, a.optimiser, mine, pc, rates, rng_, ws);
  }
  losses.insert(losses.end(), {{prefix + "policy_loss", ppo.policy_loss},
                               {prefix + "value_loss", ppo.value_loss},
                               {prefix + "entropy", ppo.entropy},
                               {prefix + "approx_kl", ppo.approx_kl},
                               {prefix + "clip_fraction", ppo.clip_fraction},
                               {prefix + "explained_variance", ppo.explained_variance},
                               {prefix + "grad_norm", ppo.grad_norm},
                               {prefix + "epochs", static_cast<double>(ppo.epochs)},
                               {prefix + "minibatch_steps", static_cast<double>(ppo.minibatch_steps)},
                               {prefix + "early_stopped", ppo.early_stopped ? 1.0 : 0.0},
                               {prefix + "learning_rate", rates.actor}});
}

void Learner::fill_stats(const PpoStats* ppo, std::vector<NamedValue> adversary_losses,
                         const std::vector<ExperienceBatchData>& batches, double wait_seconds, double update_seconds,
                         double lag_sum, std::int64_t lag_count, const LearningRates& rates) {
  LearnerStatsData& s = last_stats_;
  s = LearnerStatsData{};
  s.sender_id = config_.sender_id;
  s.run_id = config_.run_id;
  s.algorithm = config_.algorithm;
  s.update = static_cast<std::uint64_t>(update_);
  s.policy_version = version_;
  s.total_steps = static_cast<std::uint64_t>(total_steps_);
  s.target_steps = static_cast<std::uint64_t>(config_.num_updates() * config_.steps_per_update());
  const double session = std::chrono::duration<double>(Clock::now() - started_).count();
  s.elapsed_seconds = elapsed_before_ + session;
  s.steps_per_second = session > 0 ? static_cast<double>(total_steps_ - steps_at_start_) / session : 0.0;

  const auto& episodes = episodes_since_update_;
  s.episodes = episodes.size();
  s.episode_return_mean = NAN;
  s.episode_length_mean = NAN;
  if (!episodes.empty()) {
    double ret = 0, len = 0;
    std::map<std::string, std::uint64_t> outcomes;
    for (const auto& e : episodes) {
      ret += e.episode_return;
      len += e.length;
      ++outcomes[e.outcome];
    }
    s.episode_return_mean = ret / static_cast<double>(episodes.size());
    s.episode_length_mean = len / static_cast<double>(episodes.size());
    for (const auto& [name, count] : outcomes) {
      s.outcome_rates.push_back({name, static_cast<double>(count) / static_cast<double>(episodes.size())});
    }
  }
  if (!config_.level_edges.empty()) {
    s.level_edges = config_.level_edges;
    s.level_counts.assign(config_.level_edges.size() - 1, 0);
    for (const auto& e : episodes) {
      if (e.disturbance_level < 0) continue;  // no level this episode
      // Bin k holds [edge_k, edge_k+1); levels outside the edges go to the first or last bin.
      const auto it = std::upper_bound(s.level_edges.begin(), s.level_edges.end(), e.disturbance_level);
      const auto k = std::clamp<std::ptrdiff_t>(it - s.level_edges.begin() - 1, 0,
                                                static_cast<std::ptrdiff_t>(s.level_counts.size()) - 1);
      ++s.level_counts[static_cast<std::size_t>(k)];
    }
  }

  // The protagonist's losses when it was trained (always without adversaries), then the adversaries'.
  if (ppo) {
    s.losses = {{"policy_loss", ppo->policy_loss},
                {"value_loss", ppo->value_loss},
                {"entropy", ppo->entropy},
                {"approx_kl", ppo->approx_kl},
                {"old_approx_kl", ppo->old_approx_kl},
                {"clip_fraction", ppo->clip_fraction},
                {"explained_variance", ppo->explained_variance},
                {"grad_norm", ppo->grad_norm},
                {"epochs", static_cast<double>(ppo->epochs)},
                {"minibatch_steps", static_cast<double>(ppo->minibatch_steps)},
                {"early_stopped", ppo->early_stopped ? 1.0 : 0.0},
                {"learning_rate", rates.actor},
                {"critic_learning_rate", rates.critic}};
  }
  if (!adversaries_.empty()) {
    s.losses.push_back({"trained_protagonist", ppo ? 1.0 : 0.0});
    s.losses.insert(s.losses.end(), adversary_losses.begin(), adversary_losses.end());
    // Episodes per adversary (RAP's draw) and their mean protagonist return.
    std::vector<double> count(adversaries_.size(), 0.0), ret(adversaries_.size(), 0.0);
    for (const auto& e : episodes_since_update_) {
      if (e.adversary_index < 0 || e.adversary_index >= num_adversaries()) continue;
      count[static_cast<std::size_t>(e.adversary_index)] += 1;
      ret[static_cast<std::size_t>(e.adversary_index)] += e.episode_return;
    }
    for (int k = 0; k < num_adversaries(); ++k) {
      const auto i = static_cast<std::size_t>(k);
      s.losses.push_back({adversary_role(k) + "/episodes", count[i]});
      if (count[i] > 0) s.losses.push_back({adversary_role(k) + "/episode_return_mean", ret[i] / count[i]});
    }
  }
  s.policy_lag_mean = lag_count > 0 ? lag_sum / static_cast<double>(lag_count) : 0.0;
  s.stale_steps_dropped = stale_steps_dropped_;
  const auto now = Clock::now();
  for (const auto& [id, seen] : last_seen_) {
    if (std::chrono::duration<double>(now - seen).count() < config_.worker_timeout_seconds) ++s.workers_alive;
  }
  s.timings = {{"wait_seconds", wait_seconds},
               {"update_seconds", update_seconds},
               {"batches", static_cast<double>(batches.size())},
               {"rejected_batches", static_cast<double>(rejected_batches_)},
               {"surplus_steps_dropped", static_cast<double>(surplus_steps_dropped_)}};
  episodes_since_update_.clear();
}

std::int64_t Learner::run(const StopPredicate& stop) {
  const std::int64_t start = update_;
  publish_weights();
  while (!done()) {
    if (!update(stop)) break;
    if (!config_.checkpoint_dir.empty() && config_.checkpoint_every > 0 && update_ % config_.checkpoint_every == 0 &&
        !done()) {
      save_checkpoint();
    }
  }
  if (!config_.checkpoint_dir.empty() && update_ > start) save_checkpoint();
  return update_ - start;
}

// ---- checkpoints ----

fs::path Learner::save_checkpoint() {
  if (config_.checkpoint_dir.empty()) throw std::logic_error("Learner::save_checkpoint: no checkpoint_dir configured");
  const fs::path root = config_.checkpoint_dir;
  fs::create_directories(root);
  const std::string name = checkpoint_name(update_);
  const fs::path final_dir = root / name;
  // Rewriting it would remove the folder `latest` names before its replacement is in place.
  if (last_checkpoint_update_ == update_ && fs::exists(final_dir)) return final_dir;
  const fs::path tmp_dir = root / (".tmp-" + name);
  fs::remove_all(tmp_dir);
  fs::create_directories(tmp_dir);

  write_file_synced(tmp_dir / "parameters.hjnn", nn::save_parameters(model_));
  write_file_synced(tmp_dir / "adam_actor.hjnn", nn::save_adam_state(optimiser_.actor));
  write_file_synced(tmp_dir / "adam_critic.hjnn", nn::save_adam_state(optimiser_.critic));
  write_file_synced(tmp_dir / "observation_normalizer.hjnn", save_running_mean_std(obs_rms_));
  write_file_synced(tmp_dir / "reward_statistics.hjnn", save_running_mean_std(reward_scaler_.statistics()));
  for (int k = 0; k < num_adversaries(); ++k) {
    const Adversary& a = *adversaries_[static_cast<std::size_t>(k)];
    write_file_synced(tmp_dir / adversary_file(k, "parameters"), nn::save_parameters(a.model));
    write_file_synced(tmp_dir / adversary_file(k, "adam_actor"), nn::save_adam_state(a.optimiser.actor));
    write_file_synced(tmp_dir / adversary_file(k, "adam_critic"), nn::save_adam_state(a.optimiser.critic));
  }
  std::ostringstream rng_text;
  rng_text << rng_;
  std::vector<double> returns(reward_scaler_.discounted_returns().data(),
                              reward_scaler_.discounted_returns().data() + reward_scaler_.discounted_returns().size());
  nlohmann::json extras_list = nlohmann::json::array();
  if (extras_) {
    for (const auto& [file, bytes] : extras_(version_)) {
      if (file.empty() || file.find('/') != std::string::npos || file.front() == '.') {
        throw std::invalid_argument("checkpoint extra \"" + file + "\" is not a plain file name");
      }
      write_file_synced(tmp_dir / file, bytes);
      extras_list.push_back(file);
    }
  }
  const nlohmann::json state = {
      {"format", "hjarl-checkpoint"},
      {"format_version", 1},
      {"run_id", config_.run_id},
      {"shape", [&] {
         nlohmann::json shape = run_shape(config_);
         add_adversary_shape(config_, shape);
         return shape;
       }()},
      {"update", update_},
      {"policy_version", version_},
      {"total_steps", total_steps_},
      {"stale_steps_dropped", stale_steps_dropped_},
      {"rejected_batches", rejected_batches_},
      {"surplus_steps_dropped", surplus_steps_dropped_},
      {"elapsed_seconds", last_stats_.elapsed_seconds},
      {"shuffle_rng", rng_text.str()},
      {"reward_discounted_returns", returns},  // JSON doubles round-trip exactly (17 significant digits)
      {"extras", extras_list},
  };
  write_file_synced(tmp_dir / "state.json", as_bytes(state.dump(2)));
  fsync_path(tmp_dir, true);
  fs::remove_all(final_dir);
  fs::rename(tmp_dir, final_dir);
  fsync_path(root, true);
  write_file_atomically(root / "latest", as_bytes(name + "\n"));
  last_checkpoint_update_ = update_;

  // Keep the newest keep_checkpoints folders.
  std::vector<fs::path> old;
  for (const auto& entry : fs::directory_iterator(root)) {
    const std::string n = entry.path().filename().string();
    if (entry.is_directory() && n.rfind("update_", 0) == 0 && n != name) old.push_back(entry.path());
  }
  std::sort(old.begin(), old.end());
  const auto keep_others = static_cast<std::size_t>(config_.keep_checkpoints - 1);
  for (std::size_t i = 0; i + keep_others < old.size(); ++i) fs::remove_all(old[i]);
  return final_dir;
}

void Learner::resume(const fs::path& path) {
  fs::path dir = path;
  if (!fs::exists(dir / "state.json")) {
    if (!fs::exists(dir / "latest")) {
      throw std::runtime_error("resume: " + path.string() + " is neither a checkpoint folder (state.json) nor a " +
                               "checkpoint directory (latest)");
    }
    std::ifstream latest(dir / "latest");
    std::string name;
    latest >> name;
    dir = dir / name;
  }
  const nn::Bytes state_bytes = read_file(dir / "state.json");
  nlohmann::json state;
  try {
    state = nlohmann::json::parse(state_bytes.begin(), state_bytes.end());
  } catch (const std::exception& e) {
    throw std::runtime_error("resume: " + (dir / "state.json").string() + ": " + e.what());
  }
  nlohmann::json expected = run_shape(config_);
  add_adversary_shape(config_, expected);
  for (const auto& [key, value] : expected.items()) {
    if (!state["shape"].contains(key) || state["shape"][key] != value) {
      throw std::runtime_error("resume: the checkpoint " + dir.string() + " was made with " + key + " = " +
                               (state["shape"].contains(key) ? state["shape"][key].dump() : "(missing)") +
                               ", this run has " + value.dump());
    }
  }
  try {
    nn::load_parameters(model_, read_file(dir / "parameters.hjnn"));
    nn::load_adam_state(optimiser_.actor, read_file(dir / "adam_actor.hjnn"));
    nn::load_adam_state(optimiser_.critic, read_file(dir / "adam_critic.hjnn"));
    load_running_mean_std(read_file(dir / "observation_normalizer.hjnn"), obs_rms_);
    load_running_mean_std(read_file(dir / "reward_statistics.hjnn"), reward_scaler_.statistics());
    for (int k = 0; k < num_adversaries(); ++k) {
      Adversary& a = *adversaries_[static_cast<std::size_t>(k)];
      nn::load_parameters(a.model, read_file(dir / adversary_file(k, "parameters")));
      nn::load_adam_state(a.optimiser.actor, read_file(dir / adversary_file(k, "adam_actor")));
      nn::load_adam_state(a.optimiser.critic, read_file(dir / adversary_file(k, "adam_critic")));
    }
  } catch (const nn::SerialisationError& e) {
    throw std::runtime_error("resume: " + dir.string() + ": " + e.what());
  }
  const std::vector<double> returns = state.at("reward_discounted_returns").get<std::vector<double>>();
  reward_scaler_.set_discounted_returns(Eigen::Map<const Eigen::VectorXd>(returns.data(), static_cast<Index>(returns.size())));
  std::istringstream rng_text(state.at("shuffle_rng").get<std::string>());
  rng_text >> rng_;
  if (!rng_text) throw std::runtime_error("resume: " + dir.string() + ": unreadable shuffle_rng");
  update_ = state.at("update").get<std::int64_t>();
  version_ = state.at("policy_version").get<std::uint64_t>();
  total_steps_ = state.at("total_steps").get<std::int64_t>();
  stale_steps_dropped_ = state.at("stale_steps_dropped").get<std::uint64_t>();
  rejected_batches_ = state.at("rejected_batches").get<std::uint64_t>();
  surplus_steps_dropped_ = state.at("surplus_steps_dropped").get<std::uint64_t>();
  elapsed_before_ = state.at("elapsed_seconds").get<double>();
  last_checkpoint_update_ = update_;  // resumed from it: no need to write it again
  steps_at_start_ = total_steps_;
  started_ = Clock::now();
  resumed_extras_.clear();
  for (const auto& file : state.at("extras")) {
    const std::string name = file.get<std::string>();
    resumed_extras_[name] = read_file(dir / name);
  }
}

}  // namespace hjarl::rl
