#include "hjarl/rl/learner.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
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
          "expected ppo, ppo_random or hjarl, got \"" + algorithm + "\"");
  require(num_envs >= 1, "num_envs", "must be at least 1");
  require(num_steps >= 1, "num_steps", "must be at least 1");
  require(total_steps >= num_envs * num_steps, "total_steps",
          "must be at least one update's num_envs x num_steps = " + std::to_string(num_envs * num_steps));
  require(network.obs_dim >= 1 && network.act_dim >= 1, "network", "obs_dim and act_dim must be positive");
  require(std::isfinite(log_std_init), "log_std_init", "must be finite");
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
      started_(Clock::now()) {
  nn::orthogonal_init(model_, rng_, config_.log_std_init);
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

void Learner::publish_weights() { weights_.publish(weights_message()); }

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
  return b.check_shape();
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
  buffer_.compute_advantages(config_.ppo.gamma, config_.ppo.gae_lambda);
  const LearningRates rates = learning_rates(config_.ppo, update_ + 1, config_.num_updates());
  const PpoStats ppo = ppo_update(model_, optimiser_, buffer_, config_.ppo, rates, rng_, workspace_);
  // 4. The statistics learn from this batch after the update, so version v + 1 acts with them.
  if (config_.normalize_observations) obs_rms_.update(raw_obs_);
  const double update_seconds = std::chrono::duration<double>(Clock::now() - update_start).count();

  // 5. Publish.
  ++update_;
  ++version_;
  total_steps_ += needed;
  publish_weights();
  fill_stats(ppo, batches, wait_seconds, update_seconds, lag_sum, lag_count, rates);
  stats_.publish(last_stats_);
  return true;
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
  if (!bootstraps.empty()) {
    nn::Matrix<float> obs(obs_dim, static_cast<Index>(bootstraps.size()));
    for (std::size_t k = 0; k < bootstraps.size(); ++k) {
      for (Index i = 0; i < obs_dim; ++i) obs(i, static_cast<Index>(k)) = bootstraps[k].obs[i];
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

void Learner::fill_stats(const PpoStats& ppo, const std::vector<ExperienceBatchData>& batches, double wait_seconds,
                         double update_seconds, double lag_sum, std::int64_t lag_count, const LearningRates& rates) {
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
  episodes_since_update_.clear();

  s.losses = {{"policy_loss", ppo.policy_loss},
              {"value_loss", ppo.value_loss},
              {"entropy", ppo.entropy},
              {"approx_kl", ppo.approx_kl},
              {"old_approx_kl", ppo.old_approx_kl},
              {"clip_fraction", ppo.clip_fraction},
              {"explained_variance", ppo.explained_variance},
              {"grad_norm", ppo.grad_norm},
              {"epochs", static_cast<double>(ppo.epochs)},
              {"minibatch_steps", static_cast<double>(ppo.minibatch_steps)},
              {"early_stopped", ppo.early_stopped ? 1.0 : 0.0},
              {"learning_rate", rates.actor},
              {"critic_learning_rate", rates.critic}};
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
      {"shape", run_shape(config_)},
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
  const nlohmann::json expected = run_shape(config_);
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
