#include "hjarl/worker/rollout_worker.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "hjarl/hj/value_function_file.hpp"
#include "hjarl/nn/gaussian.hpp"
#include "hjarl/nn/serialisation.hpp"

namespace hjarl::worker {

namespace {

using Clock = std::chrono::steady_clock;

// The stream of a saved state. RandomStream has no constructor from a state; it is a trivially copyable
// xoshiro256** state of four words, so its object representation is exactly that state.
static_assert(std::is_trivially_copyable_v<sim::RandomStream> && sizeof(sim::RandomStream) == 32);
sim::RandomStream stream_from_state(const std::array<std::uint64_t, 4>& s) { return std::bit_cast<sim::RandomStream>(s); }

// Action noise of worker w: its own engine, seeded by SplitMix64 from the run seed and the worker index, so no
// two workers of a run share noise and the environment streams (xoshiro jumps) stay separate from it.
std::uint64_t noise_seed(std::uint64_t run_seed, int worker_index) {
  std::uint64_t s = run_seed ^ (0xA5A5'5A5A'0F0F'F0F0ull + static_cast<std::uint64_t>(worker_index));
  sim::splitmix64(s);
  return sim::splitmix64(s);
}

// ---- a small byte writer/reader for the worker state ----
constexpr char kStateMagic[8] = {'H', 'J', 'W', 'O', 'R', 'K', 'R', '1'};

struct Writer {
  nn::Bytes out;
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), p, p + sizeof(T));
  }
  void put_bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    out.insert(out.end(), p, p + n);
  }
};

struct Reader {
  nn::ByteView in;
  std::size_t pos = 0;
  template <class T>
  T get() {
    T v;
    get_bytes(&v, sizeof(T));
    return v;
  }
  void get_bytes(void* data, std::size_t n) {
    if (pos + n > in.size()) throw std::runtime_error("worker state: truncated buffer");
    std::memcpy(data, in.data() + pos, n);
    pos += n;
  }
};

bool all_finite(const nn::ActorCritic<float>& model) {
  const auto theta = model.parameters();
  for (nn::Index i = 0; i < theta.size(); ++i) {
    if (!std::isfinite(theta[i])) return false;
  }
  return true;
}

}  // namespace

RolloutWorker::RolloutWorker(RolloutWorkerConfig config, const sim::TaskConfig& task, sim::ValueFunctionResolver resolver,
                             rl::WeightsSubscriber& weights, rl::ExperienceSink& experience)
    : config_(std::move(config)),
      task_(task),
      value_functions_(std::move(resolver)),
      weights_(weights),
      experience_(experience),
      noise_(noise_seed(config_.run_seed, config_.worker_index)) {
  if (config_.num_envs < 1) throw std::invalid_argument("RolloutWorker: num_envs must be at least 1");
  if (config_.num_steps < 1) throw std::invalid_argument("RolloutWorker: num_steps must be at least 1");
  if (config_.worker_index < 0) throw std::invalid_argument("RolloutWorker: worker_index must be >= 0");
  task_.seed = config_.run_seed;
  if (task_.disturbance.kind == sim::DisturbanceKind::external) {
    num_adversaries_ = std::max(1, config_.adversaries);
  } else if (config_.adversaries > 0) {
    throw std::invalid_argument("RolloutWorker: learned adversaries act through task disturbance kind external, not " +
                                std::string(sim::disturbance_kind_name(task_.disturbance.kind)));
  }
  envs_.resize(static_cast<std::size_t>(config_.num_envs));
  for (int e = 0; e < config_.num_envs; ++e) {
    Slot& s = envs_[static_cast<std::size_t>(e)];
    s.env = sim::make_environment(task_, value_functions_);
    s.disturbance = sim::make_disturbance(task_, value_functions_);
    s.env->set_disturbance(s.disturbance.get());
    s.stream = sim::RandomStream::for_stream(task_.seed, config_.env_index(e));
    if (num_adversaries_ > 0) s.external = dynamic_cast<sim::ExternalDisturbance*>(s.disturbance.get());
  }
  obs_dim_ = envs_.front().env->spec().observation.dim();
  act_dim_ = envs_.front().env->spec().action.dim();
  if (num_adversaries_ > 0) {
    adv_dim_ = envs_.front().env->spec().adversary.disturbance.dim();
    if (!envs_.front().external || adv_dim_ < 1) throw std::logic_error("RolloutWorker: no external disturbance to drive");
    adversary_models_.resize(static_cast<std::size_t>(num_adversaries_));
    adversary_ws_.resize(static_cast<std::size_t>(num_adversaries_));
    adversary_incoming_.resize(static_cast<std::size_t>(num_adversaries_));
    adversary_accepted_.resize(static_cast<std::size_t>(num_adversaries_));
    adversary_actions_.resize(adv_dim_, config_.num_envs);
    adversary_log_probs_.assign(static_cast<std::size_t>(num_adversaries_), nn::Vector<float>(config_.num_envs));
    for (Slot& s : envs_) s.episode_adversary_actions.reserve(static_cast<std::size_t>(s.env->spec().max_steps * adv_dim_));
  }
  for (Slot& s : envs_) {
    s.obs.resize(static_cast<std::size_t>(obs_dim_));
    s.episode_actions.reserve(static_cast<std::size_t>(s.env->spec().max_steps * act_dim_));
    start_episode(s);
  }
  z_.resize(obs_dim_, config_.num_envs);
  actions_.resize(act_dim_, config_.num_envs);
  log_probs_.resize(config_.num_envs);
  bootstrap_.resize(envs_.size());
}

void RolloutWorker::start_episode(Slot& s) {
  s.stream_at_reset = s.stream;
  s.env->reset(s.stream, s.obs);
  // RAP: the episode's adversary, uniform over the population, from the environment's stream (replays with it).
  if (num_adversaries_ == 1) s.adversary = 0;
  if (num_adversaries_ > 1) {
    s.adversary = std::min(num_adversaries_ - 1, static_cast<int>(s.stream.uniform() * num_adversaries_));
  }
  s.episode_adversary_actions.clear();
  s.episode_actions.clear();
  s.episode_return = 0.0;
  s.episode_length = 0;
}

std::string RolloutWorker::load_weights(const rl::PolicyWeightsMessage& w, std::unique_ptr<nn::ActorCritic<float>>& model,
                                        nn::Bytes& accepted, int act_dim) {
  if (w.run_id != config_.run_id) return "another run (this one is \"" + config_.run_id + "\")";
  try {
    if (!model) {
      // First weights: the architecture comes from the learner; the only allocation of these networks.
      auto built = std::make_unique<nn::ActorCritic<float>>(nn::load_actor_critic<float>(w.parameters));
      if (built->obs_dim() != obs_dim_ || built->act_dim() != act_dim) {
        return "networks for " + std::to_string(built->obs_dim()) + " observations and " +
               std::to_string(built->act_dim()) + " actions, the task has " + std::to_string(obs_dim_) + " and " +
               std::to_string(act_dim);
      }
      if (!all_finite(*built)) return "non-finite parameters";
      model = std::move(built);
    } else {
      nn::load_parameters(*model, w.parameters);  // in place, no allocation
      if (!all_finite(*model)) {
        nn::load_parameters(*model, accepted);
        return "non-finite parameters";
      }
    }
  } catch (const nn::SerialisationError& e) {
    if (model && !accepted.empty()) nn::load_parameters(*model, accepted);
    return e.what();
  }
  accepted = w.parameters;  // copy-assignment into the same size: no allocation after the first
  return {};
}

bool RolloutWorker::accept(const rl::PolicyWeightsMessage& w) {
  const auto refuse = [&](const std::string& role, const std::string& why) {
    spdlog::error("{}: refusing {} weights version {} of run \"{}\": {}", config_.sender_id(), role, w.policy_version,
                  w.run_id, why);
    return false;
  };
  const bool first = !model_;
  if (const std::string why = load_weights(w, model_, accepted_parameters_, act_dim_); !why.empty()) {
    return refuse(w.role, why);
  }
  if (first) {
    ws_ = nn::ActorCriticWorkspace<float>(*model_, config_.num_envs);
    obs_rms_ = rl::RunningMeanStd(obs_dim_);
  }
  normalise_ = !w.observation_normalizer.empty();
  try {
    if (normalise_) rl::load_running_mean_std(w.observation_normalizer, obs_rms_);
  } catch (const nn::SerialisationError& e) {
    return refuse(w.role, e.what());
  }
  for (int k = 0; k < num_adversaries_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const bool built = adversary_models_[i] != nullptr;
    if (const std::string why = load_weights(adversary_incoming_[i], adversary_models_[i], adversary_accepted_[i], adv_dim_);
        !why.empty()) {
      return refuse(adversary_incoming_[i].role, why);
    }
    if (!built) adversary_ws_[i] = nn::ActorCriticWorkspace<float>(*adversary_models_[i], config_.num_envs);
  }
  version_ = static_cast<std::int64_t>(w.policy_version);
  return true;
}

bool RolloutWorker::follow_weights(std::chrono::milliseconds timeout) {
  // Newer than both the weights in use and any refused ones, or a refused version would come back at once
  // (latest-wins keeps it) and the loop would spin on it.
  if (!pending_) {
    if (!weights_.wait_newer(rl::kProtagonistRole, std::max(version_, refused_version_), timeout, incoming_)) return false;
    pending_ = true;
  }
  // The adversaries of at least the protagonist's version (the learner publishes them first; over DDS they may
  // arrive later: the protagonist's weights wait in incoming_ meanwhile).
  const auto v = static_cast<std::int64_t>(incoming_.policy_version);
  for (int k = 0; k < num_adversaries_; ++k) {
    rl::PolicyWeightsMessage& m = adversary_incoming_[static_cast<std::size_t>(k)];
    if (!m.parameters.empty() && static_cast<std::int64_t>(m.policy_version) >= v) continue;
    if (!weights_.wait_newer(rl::adversary_role(k), v - 1, timeout, m)) return false;
  }
  pending_ = false;
  if (accept(incoming_)) return true;
  refused_version_ = v;
  return false;
}

void RolloutWorker::collect(rl::ExperienceBatchData& b) {
  if (!model_) throw std::logic_error("RolloutWorker::collect: no weights yet (follow_weights first)");
  const auto started = Clock::now();
  const int E = config_.num_envs, T = config_.num_steps;
  const std::size_t n = static_cast<std::size_t>(E) * static_cast<std::size_t>(T);
  b.sender_id = config_.sender_id();
  b.run_id = config_.run_id;
  b.policy_version = static_cast<std::uint64_t>(version_);
  b.batch_sequence = batch_sequence_++;
  b.env_count = static_cast<std::uint32_t>(E);
  b.steps = static_cast<std::uint32_t>(T);
  b.observation_dim = static_cast<std::uint32_t>(obs_dim_);
  b.action_dim = static_cast<std::uint32_t>(act_dim_);
  b.observations.resize(n * static_cast<std::size_t>(obs_dim_));
  b.actions.resize(n * static_cast<std::size_t>(act_dim_));
  b.log_probs.resize(n);
  b.rewards.resize(n);
  b.values.resize(n);
  b.terminated.assign(n, 0);
  b.truncated.assign(n, 0);
  b.last_observations.resize(static_cast<std::size_t>(E * obs_dim_));
  b.adversary_index = num_adversaries_ == 1 ? 0 : -1;
  b.adversary_actions.resize(num_adversaries_ > 0 ? n * static_cast<std::size_t>(adv_dim_) : 0);
  b.adversary_log_probs.resize(num_adversaries_ > 0 ? n : 0);
  b.adversary_indices.resize(num_adversaries_ > 1 ? n : 0);
  b.episodes.clear();
  for (auto& v : bootstrap_) v.clear();

  const auto log_std = model_->log_std();
  for (int t = 0; t < T; ++t) {
    for (int e = 0; e < E; ++e) {
      const Slot& s = envs_[static_cast<std::size_t>(e)];
      const std::size_t idx = static_cast<std::size_t>(e) * T + static_cast<std::size_t>(t);  // env-major
      std::memcpy(b.observations.data() + idx * obs_dim_, s.obs.data(), sizeof(float) * obs_dim_);
      for (int i = 0; i < obs_dim_; ++i) z_(i, e) = s.obs[static_cast<std::size_t>(i)];
    }
    if (normalise_) obs_rms_.normalise(z_, config_.observation_clip);
    nn::forward(*model_, ws_, z_);
    const auto mean = ws_.mean();
    for (int e = 0; e < E; ++e) nn::sample_gaussian(mean.col(e), log_std, noise_, actions_.col(e));
    nn::gaussian_log_prob(mean, log_std, actions_, log_probs_);
    if (num_adversaries_ > 0) {
      // Each adversary's networks on every column, then each environment samples from its episode's adversary.
      for (int k = 0; k < num_adversaries_; ++k) nn::forward_actor(*adversary_models_[static_cast<std::size_t>(k)], adversary_ws_[static_cast<std::size_t>(k)], z_);
      for (int e = 0; e < E; ++e) {
        const auto k = static_cast<std::size_t>(envs_[static_cast<std::size_t>(e)].adversary);
        nn::sample_gaussian(adversary_ws_[k].mean().col(e), adversary_models_[k]->log_std(), noise_, adversary_actions_.col(e));
      }
      for (int k = 0; k < num_adversaries_; ++k) {
        const auto i = static_cast<std::size_t>(k);
        nn::gaussian_log_prob(adversary_ws_[i].mean(), adversary_models_[i]->log_std(), adversary_actions_,
                              adversary_log_probs_[i]);
      }
    }
    const auto values = ws_.values();
    for (int e = 0; e < E; ++e) {
      Slot& s = envs_[static_cast<std::size_t>(e)];
      const std::size_t idx = static_cast<std::size_t>(e) * T + static_cast<std::size_t>(t);
      const std::span<const float> action(actions_.col(e).data(), static_cast<std::size_t>(act_dim_));
      std::memcpy(b.actions.data() + idx * act_dim_, action.data(), sizeof(float) * act_dim_);
      b.log_probs[idx] = log_probs_[e];
      b.values[idx] = values[e];
      s.episode_actions.insert(s.episode_actions.end(), action.begin(), action.end());
      if (num_adversaries_ > 0) {
        const std::span<const float> adv(adversary_actions_.col(e).data(), static_cast<std::size_t>(adv_dim_));
        std::memcpy(b.adversary_actions.data() + idx * adv_dim_, adv.data(), sizeof(float) * adv_dim_);
        b.adversary_log_probs[idx] = adversary_log_probs_[static_cast<std::size_t>(s.adversary)][e];
        if (num_adversaries_ > 1) b.adversary_indices[idx] = s.adversary;
        s.episode_adversary_actions.insert(s.episode_adversary_actions.end(), adv.begin(), adv.end());
        s.external->set_action(adv);
      }
      const sim::StepResult r = s.env->step(action, s.obs);
      b.rewards[idx] = static_cast<float>(r.reward);
      s.episode_return += r.reward;
      ++s.episode_length;
      // An episode that ends inside the task is not bootstrapped, even when it also hit the time limit.
      b.terminated[idx] = r.terminated ? 1 : 0;
      b.truncated[idx] = (r.truncated && !r.terminated) ? 1 : 0;
      if (r.terminated || r.truncated) {
        if (b.truncated[idx]) bootstrap_[static_cast<std::size_t>(e)].insert(bootstrap_[static_cast<std::size_t>(e)].end(), s.obs.begin(), s.obs.end());
        rl::EpisodeSummaryData summary;
        summary.episode_return = s.episode_return;
        summary.length = s.episode_length;
        summary.outcome = std::string(sim::outcome_name(r.info.outcome));
        summary.disturbance_level = std::isnan(r.info.disturbance_level) ? -1.0 : r.info.disturbance_level;
        summary.adversary_index = s.adversary;
        b.episodes.push_back(std::move(summary));
        start_episode(s);
      }
    }
  }
  b.bootstrap_observations.clear();
  for (int e = 0; e < E; ++e) {
    const auto& v = bootstrap_[static_cast<std::size_t>(e)];
    b.bootstrap_observations.insert(b.bootstrap_observations.end(), v.begin(), v.end());  // environment-major order
    std::memcpy(b.last_observations.data() + static_cast<std::size_t>(e * obs_dim_),
                envs_[static_cast<std::size_t>(e)].obs.data(), sizeof(float) * obs_dim_);
  }
  sampling_seconds_ = sampling_seconds_.load() + std::chrono::duration<double>(Clock::now() - started).count();
}

void RolloutWorker::run(const std::atomic<bool>& stop) {
  rl::ExperienceBatchData batch;
  auto waiting_since = Clock::now();
  while (!stop.load()) {
    // Weights: in synchronous mode a newer version before every batch; otherwise whatever is newest.
    if (version_ < 0 || config_.wait_for_new_weights) {
      if (!follow_weights(config_.poll)) {
        const double waited = std::chrono::duration<double>(Clock::now() - waiting_since).count();
        const bool resend = version_ >= 0 && config_.resend_after_seconds > 0 && waited > config_.resend_after_seconds;
        if (!resend) continue;
      }
    } else {
      follow_weights(std::chrono::milliseconds(0));
    }
    {
      nn::Bytes state = save_state();
      std::lock_guard lock(snapshot_mutex_);
      snapshot_ = std::move(state);
      snapshot_version_ = version_;
    }
    snapshot_changed_.notify_all();
    collect(batch);
    while (!stop.load()) {
      if (experience_.send(std::move(batch), config_.send_timeout)) break;
    }
    waiting_since = Clock::now();
  }
}

std::optional<nn::Bytes> RolloutWorker::state_at_version(std::uint64_t version, std::chrono::milliseconds timeout) {
  std::unique_lock lock(snapshot_mutex_);
  if (!snapshot_changed_.wait_for(lock, timeout, [&] { return snapshot_version_ == static_cast<std::int64_t>(version); })) {
    return std::nullopt;
  }
  return snapshot_;
}

nn::Bytes RolloutWorker::save_state() const {
  Writer w;
  w.put_bytes(kStateMagic, sizeof(kStateMagic));
  w.put(static_cast<std::uint32_t>(config_.num_envs));
  w.put(static_cast<std::uint32_t>(obs_dim_));
  w.put(static_cast<std::uint32_t>(act_dim_));
  w.put(batch_sequence_);
  std::ostringstream noise;
  noise << noise_;
  const std::string text = noise.str();
  w.put(static_cast<std::uint64_t>(text.size()));
  w.put_bytes(text.data(), text.size());
  for (const Slot& s : envs_) {
    w.put(s.stream_at_reset.state());
    w.put(static_cast<std::uint64_t>(s.episode_actions.size()));
    w.put_bytes(s.episode_actions.data(), sizeof(float) * s.episode_actions.size());
    // With learned adversaries: theirs too (the episode's adversary replays from the stream).
    if (num_adversaries_ > 0) w.put_bytes(s.episode_adversary_actions.data(), sizeof(float) * s.episode_adversary_actions.size());
  }
  w.put(nn::crc32c(w.out));
  return std::move(w.out);
}

void RolloutWorker::restore_state(nn::ByteView bytes) {
  if (bytes.size() < sizeof(kStateMagic) + 4 || std::memcmp(bytes.data(), kStateMagic, sizeof(kStateMagic)) != 0) {
    throw std::runtime_error("worker state: not a worker state buffer");
  }
  std::uint32_t crc = 0;
  std::memcpy(&crc, bytes.data() + bytes.size() - 4, 4);
  if (crc != nn::crc32c(bytes.first(bytes.size() - 4))) throw std::runtime_error("worker state: checksum mismatch");
  Reader r{bytes.first(bytes.size() - 4), sizeof(kStateMagic)};
  const auto envs = r.get<std::uint32_t>(), obs_dim = r.get<std::uint32_t>(), act_dim = r.get<std::uint32_t>();
  if (envs != static_cast<std::uint32_t>(config_.num_envs) || obs_dim != static_cast<std::uint32_t>(obs_dim_) ||
      act_dim != static_cast<std::uint32_t>(act_dim_)) {
    throw std::runtime_error("worker state: saved for " + std::to_string(envs) + " environments of " +
                             std::to_string(obs_dim) + "/" + std::to_string(act_dim) + " dims, this worker has " +
                             std::to_string(config_.num_envs) + " of " + std::to_string(obs_dim_) + "/" +
                             std::to_string(act_dim_));
  }
  batch_sequence_ = r.get<std::uint64_t>();
  std::string text(r.get<std::uint64_t>(), '\0');
  r.get_bytes(text.data(), text.size());
  std::istringstream noise(text);
  noise >> noise_;
  if (!noise) throw std::runtime_error("worker state: unreadable action-noise engine");
  for (Slot& s : envs_) {
    s.stream = stream_from_state(r.get<std::array<std::uint64_t, 4>>());
    std::vector<float> actions(r.get<std::uint64_t>());
    if (actions.size() % static_cast<std::size_t>(act_dim_) != 0) throw std::runtime_error("worker state: ragged actions");
    r.get_bytes(actions.data(), sizeof(float) * actions.size());
    std::vector<float> adversary_actions(num_adversaries_ > 0 ? actions.size() / static_cast<std::size_t>(act_dim_) *
                                                                    static_cast<std::size_t>(adv_dim_)
                                                              : 0);
    r.get_bytes(adversary_actions.data(), sizeof(float) * adversary_actions.size());
    // Replay: the same stream gives the same reset, the same actions the same episode (environments and
    // disturbance sources are deterministic given both).
    start_episode(s);
    for (std::size_t k = 0; k < actions.size(); k += static_cast<std::size_t>(act_dim_)) {
      const std::span<const float> a(actions.data() + k, static_cast<std::size_t>(act_dim_));
      s.episode_actions.insert(s.episode_actions.end(), a.begin(), a.end());
      if (num_adversaries_ > 0) {
        const std::size_t step = k / static_cast<std::size_t>(act_dim_);
        const std::span<const float> d(adversary_actions.data() + step * static_cast<std::size_t>(adv_dim_),
                                       static_cast<std::size_t>(adv_dim_));
        s.episode_adversary_actions.insert(s.episode_adversary_actions.end(), d.begin(), d.end());
        s.external->set_action(d);
      }
      const sim::StepResult res = s.env->step(a, s.obs);
      s.episode_return += res.reward;
      ++s.episode_length;
      if (res.terminated || res.truncated) throw std::runtime_error("worker state: the replayed episode ended early");
    }
  }
  if (r.pos != r.in.size()) throw std::runtime_error("worker state: trailing bytes");
}

sim::ValueFunctionResolver file_value_function_resolver(const std::string& dir, const std::string& solve_config) {
  // Loaded tables shared by every worker of the process (LocalValueFunction copies share the table).
  struct Shared {
    std::mutex mutex;
    std::map<std::string, std::shared_ptr<const hj::ValueFunction>> loaded;
  };
  auto shared = std::make_shared<Shared>();
  return [shared, dir, solve_config](const std::string& name) -> std::shared_ptr<hj::ValueFunctionSource> {
    std::shared_ptr<const hj::ValueFunction> vf;
    {
      std::lock_guard lock(shared->mutex);
      auto& slot = shared->loaded[name];
      if (!slot) {
        const std::filesystem::path stem = std::filesystem::path(dir) / name;
        if (!std::filesystem::exists(stem.string() + ".npy") || !std::filesystem::exists(stem.string() + ".json")) {
          shared->loaded.erase(name);
          throw std::runtime_error("value function \"" + name + "\" not found (" + stem.string() +
                                   ".{npy,json}): solve it first with `hjarl-solver solve -c " + solve_config + "`");
        }
        slot = std::make_shared<const hj::ValueFunction>(hj::load_value_function(stem));
      }
      vf = slot;
    }
    return std::make_shared<hj::LocalValueFunction>(*vf);
  };
}

}  // namespace hjarl::worker
