#include "hjarl/worker/training.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "hjarl/common/sha256.hpp"
#include "hjarl/logs/run_logs.hpp"
#include "hjarl/nn/serialisation.hpp"
#include "hjarl/sim/external_disturbance.hpp"
#include "hjarl/worker/rollout_worker.hpp"

namespace hjarl::worker {

namespace fs = std::filesystem;

// ---- configuration ----

namespace {

// What each algorithm trains against; the task's disturbance must be of these kinds.
std::vector<sim::DisturbanceKind> allowed_kinds(const std::string& algorithm) {
  using K = sim::DisturbanceKind;
  if (algorithm == "ppo") return {K::none};
  if (algorithm == "ppo_random") return {K::random};
  if (algorithm == "rarl" || algorithm == "rap") return {K::external};
  return {K::hj_boltzmann, K::hj, K::hj_attacker};  // hjarl
}

// The default disturbance section of an algorithm on a task, as YAML; empty when there is none to assume.
std::string default_disturbance(const std::string& algorithm, const std::string& task) {
  if (algorithm == "ppo") return "{kind: none}";
  if (algorithm == "ppo_random") return "{kind: random}";
  if (algorithm == "rarl" || algorithm == "rap") return "{kind: external}";
  if (task == "reach_avoid_sig") return "{kind: hj_attacker, value_function_1v1: sig_1v1, value_function_1v0: sig_1v0}";
  if (task == "reach_avoid_dubins") return "{kind: hj_attacker, value_function_1v0: dubins_1v0}";
  return {};  // the quadrotor's and the pendulum's level sets must be named
}

}  // namespace

TrainConfig read_train_config(const config::Document& doc_in) {
  config::Document doc = doc_in;  // shares the tree: defaults inserted below are visible to the caller's dump()
  const config::Node root = doc.root();
  TrainConfig c;
  rl::LearnerConfig& l = c.learner;

  const config::Node run = root.child("run");
  c.name = run.get<std::string>("name", "run");
  l.run_id = c.name;
  l.seed = run.get<std::uint64_t>("seed", 1);
  l.total_steps = run.get_in_range<std::int64_t>("total_steps", 1, std::int64_t{1} << 50);
  c.workers = run.get_in_range("workers", 1, 1024, 1);
  c.output_dir = run.get<std::string>("output_dir", "results/train/" + c.name);
  c.overwrite = run.get<bool>("overwrite", false);
  l.checkpoint_every = run.get_in_range<std::int64_t>("checkpoint_every", 0, std::int64_t{1} << 40, 50);
  l.keep_checkpoints = run.get_in_range("keep_checkpoints", 1, 1000, 2);
  c.queue_capacity = static_cast<std::size_t>(run.get_in_range<std::int64_t>("queue_capacity", 0, 1 << 20, 0));
  c.value_function_dir = run.get<std::string>("value_function_dir", c.value_function_dir);
  c.solve_config = run.get<std::string>("solve_config", c.solve_config);
  c.resend_after_seconds = run.get_in_range("resend_after_seconds", 0.0, 1e9, 0.0);

  l.algorithm = root.get_enum("algorithm", {"ppo", "ppo_random", "hjarl", "rarl", "rap"});

  {
    const config::Node task = root.child("task");
    if (task.has("seed")) task.at("seed").fail("a training run has one seed: set run.seed instead");
    if (!task.has("disturbance")) {
      const std::string fallback = default_disturbance(l.algorithm, task.get<std::string>("name"));
      if (fallback.empty()) {
        task.fail("algorithm " + l.algorithm + " on this task needs an explicit task.disturbance (its value functions)");
      }
      doc.set("task.disturbance", fallback);
    }
  }
  c.task = sim::read_task_config(root.child("task"));
  c.task.seed = l.seed;
  const auto kinds = allowed_kinds(l.algorithm);
  if (std::find(kinds.begin(), kinds.end(), c.task.disturbance.kind) == kinds.end()) {
    root.child("task").child("disturbance").at("kind").fail(
        "algorithm " + l.algorithm + " does not train against disturbance kind " +
        std::string(sim::disturbance_kind_name(c.task.disturbance.kind)));
  }

  const config::Node rollout = root.child("rollout");
  l.num_envs = rollout.get_in_range<std::int64_t>("num_envs", 1, 1 << 20);
  l.num_steps = rollout.get_in_range<std::int64_t>("num_steps", 1, 1 << 24);
  if (l.num_envs % c.workers != 0) {
    rollout.at("num_envs").fail("must be a multiple of run.workers (" + std::to_string(c.workers) +
                                "): every worker runs the same number of environments");
  }

  const auto spec = sim::make_environment(c.task)->spec();
  l.network.obs_dim = spec.observation.dim();
  l.network.act_dim = spec.action.dim();
  if (const auto policy = root.optional_child("policy")) {
    l.network.actor_hidden = policy->get<std::vector<std::int64_t>>("actor_hidden", {64, 64});
    l.network.critic_hidden = policy->get<std::vector<std::int64_t>>("critic_hidden", {64, 64});
    for (const char* key : {"actor_hidden", "critic_hidden"}) {
      for (auto w : key == std::string("actor_hidden") ? l.network.actor_hidden : l.network.critic_hidden) {
        if (w < 1) policy->at(key).fail("widths must be positive");
      }
    }
    l.network.activation = policy->get_enum("activation", {"tanh", "relu"}, "tanh") == "relu" ? nn::Activation::relu
                                                                                              : nn::Activation::tanh;
    l.log_std_init = policy->get_in_range("log_std_init", -20.0, 5.0, 0.0);
    if (policy->has("log_std_final")) l.log_std_final = policy->get_in_range("log_std_final", -20.0, 5.0);
    l.normalize_observations = policy->get<bool>("normalize_observations", false);
    l.observation_clip = policy->get_positive("observation_clip", 10.0);
    l.normalize_rewards = policy->get<bool>("normalize_rewards", false);
    l.reward_scale = policy->get_positive("reward_scale", 1.0);
  }

  if (const auto ppo = root.optional_child("ppo")) {
    rl::PpoConfig& p = l.ppo;
    p.learning_rate = ppo->get_in_range("learning_rate", 0.0, 1.0, p.learning_rate);
    p.critic_learning_rate = ppo->get_in_range("critic_learning_rate", 0.0, 1.0, p.critic_learning_rate);
    p.anneal_lr = ppo->get<bool>("anneal_lr", p.anneal_lr);
    p.gamma = ppo->get_in_range("gamma", 0.0, 1.0, p.gamma);
    p.gae_lambda = ppo->get_in_range("gae_lambda", 0.0, 1.0, p.gae_lambda);
    p.num_minibatches = ppo->get_in_range("num_minibatches", 1, 1 << 24, p.num_minibatches);
    p.update_epochs = ppo->get_in_range("update_epochs", 1, 10000, p.update_epochs);
    p.norm_adv = ppo->get<bool>("norm_adv", p.norm_adv);
    p.clip_coef = ppo->get_in_range("clip_coef", 1e-9, 10.0, p.clip_coef);
    p.clip_vloss = ppo->get<bool>("clip_vloss", p.clip_vloss);
    p.ent_coef = ppo->get_in_range("ent_coef", 0.0, 10.0, p.ent_coef);
    p.vf_coef = ppo->get_in_range("vf_coef", 0.0, 100.0, p.vf_coef);
    p.max_grad_norm = ppo->get_in_range("max_grad_norm", 1e-9, 1e9, p.max_grad_norm);
    p.target_kl = ppo->get_in_range("target_kl", 0.0, 1e9, p.target_kl);
    p.target_kl_factor = ppo->get_in_range("target_kl_factor", 1e-9, 1e9, p.target_kl_factor);
    p.adam_eps = ppo->get_in_range("adam_eps", 0.0, 1.0, p.adam_eps);
  }
  // Potential-based shaping keeps the optimal policies only with the learner's own discount.
  if (const auto* sig = std::get_if<sim::ReachAvoidSigConfig>(&c.task.env);
      sig && sig->distance_potential && sig->shaping_gamma != l.ppo.gamma) {
    root.child("task").child("env").fail("distance_reward: potential needs shaping_gamma = ppo.gamma (" +
                                         std::to_string(l.ppo.gamma) + "), got " + std::to_string(sig->shaping_gamma));
  }

  // RARL/RAP: the adversaries (defaults: the protagonist's architecture and PPO settings; RAP 2 of them).
  const bool learned = l.algorithm == "rarl" || l.algorithm == "rap";
  if (const auto adv = root.optional_child("adversary"); adv && !learned) {
    adv->fail("only algorithms rarl and rap train adversaries");
  }
  if (learned) {
    rl::AdversaryConfig& a = l.adversary;
    a.network = l.network;
    a.network.act_dim = spec.adversary.disturbance.dim();
    a.log_std_init = l.log_std_init;
    a.ppo = l.ppo;
    a.count = l.algorithm == "rarl" ? 1 : 2;
    if (const auto adv = root.optional_child("adversary")) {
      if (l.algorithm == "rap") {
        a.count = adv->get_in_range("count", 1, 1024, 2);
      } else if (adv->has("count")) {
        if (adv->get<int>("count") != 1) adv->at("count").fail("rarl trains exactly one adversary (rap: a population)");
      }
      a.protagonist_updates = adv->get_in_range("protagonist_updates", 1, 1 << 20, a.protagonist_updates);
      a.adversary_updates = adv->get_in_range("adversary_updates", 1, 1 << 20, a.adversary_updates);
      a.simultaneous = adv->get<bool>("simultaneous", a.simultaneous);
      a.network.actor_hidden = adv->get<std::vector<std::int64_t>>("actor_hidden", a.network.actor_hidden);
      a.network.critic_hidden = adv->get<std::vector<std::int64_t>>("critic_hidden", a.network.critic_hidden);
      for (const char* key : {"actor_hidden", "critic_hidden"}) {
        for (auto w : key == std::string("actor_hidden") ? a.network.actor_hidden : a.network.critic_hidden) {
          if (w < 1) adv->at(key).fail("widths must be positive");
        }
      }
      a.log_std_init = adv->get_in_range("log_std_init", -20.0, 5.0, a.log_std_init);
      a.ppo.learning_rate = adv->get_in_range("learning_rate", 0.0, 1.0, a.ppo.learning_rate);
      a.ppo.critic_learning_rate = adv->get_in_range("critic_learning_rate", 0.0, 1.0, a.ppo.critic_learning_rate);
    }
  }

  if (const auto eval = root.optional_child("evaluation")) {
    c.evaluation.episodes = eval->get_in_range("episodes", 0, 1 << 24, 0);
    c.evaluation.seed = eval->get<std::uint64_t>("seed", c.evaluation.seed);
  }

  // Level histogram: bins centred on the disturbance's levels unless given.
  const auto& levels = c.task.disturbance.levels;
  if (const auto stats = root.optional_child("stats"); stats && stats->has("level_edges")) {
    l.level_edges = stats->get<std::vector<double>>("level_edges");
  } else if (levels.size() >= 2) {
    l.level_edges.push_back(levels.front() - 0.5 * (levels[1] - levels[0]));
    for (std::size_t i = 0; i + 1 < levels.size(); ++i) l.level_edges.push_back(0.5 * (levels[i] + levels[i + 1]));
    l.level_edges.push_back(levels.back() + 0.5 * (levels.back() - levels[levels.size() - 2]));
  }

  doc.check_all_used();
  try {
    l.validate();
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(doc.source() + ": " + e.what());
  }
  return c;
}

// ---- evaluation and export ----

EvaluationResult evaluate_policy(const sim::TaskConfig& task, sim::ValueFunctionResolver resolver,
                                 const nn::ActorCritic<float>& model, const rl::RunningMeanStd* obs_rms,
                                 double observation_clip, int episodes, std::uint64_t seed,
                                 const std::vector<const nn::ActorCritic<float>*>& adversaries) {
  sim::ValueFunctionCache cache(std::move(resolver));
  auto env = sim::make_environment(task, cache);
  auto disturbance = sim::make_disturbance(task, cache);
  env->set_disturbance(disturbance.get());
  sim::RandomStream stream = sim::RandomStream::for_stream(seed, 0);
  const int obs_dim = env->spec().observation.dim();
  std::vector<float> obs(static_cast<std::size_t>(obs_dim));
  nn::Vector<float> z(obs_dim);
  nn::ActorCriticWorkspace<float> ws(model, 1);
  auto* external = dynamic_cast<sim::ExternalDisturbance*>(disturbance.get());
  if (!adversaries.empty() && !external) {
    throw std::invalid_argument("evaluate_policy: adversaries act through task disturbance kind external");
  }
  std::vector<nn::ActorCriticWorkspace<float>> adversary_ws;
  for (const auto* a : adversaries) adversary_ws.emplace_back(*a, 1);
  EvaluationResult out;
  out.episodes = episodes;
  std::vector<double> returns;
  std::map<std::string, int> outcomes;
  double length = 0;
  for (int k_episode = 0; k_episode < episodes; ++k_episode) {
    env->reset(stream, obs);
    EvaluationEpisode record;
    record.initial_state.assign(env->state().begin(), env->state().end());
    double ret = 0;
    for (;;) {
      for (int i = 0; i < obs_dim; ++i) z[i] = obs[static_cast<std::size_t>(i)];
      if (obs_rms) {
        nn::MatrixView<float> zm(z.data(), obs_dim, 1);
        obs_rms->normalise(zm, observation_clip);
      }
      const auto mu = nn::mean_action(model, ws, z);
      if (!adversaries.empty()) {
        const auto k = static_cast<std::size_t>(k_episode % static_cast<int>(adversaries.size()));
        const auto d = nn::mean_action(*adversaries[k], adversary_ws[k], z);
        external->set_action({d.data(), static_cast<std::size_t>(d.size())});
      }
      const sim::StepResult r = env->step({mu.data(), static_cast<std::size_t>(mu.size())}, obs);
      ret += r.reward;
      if (r.terminated || r.truncated) {
        record.outcome = std::string(sim::outcome_name(r.info.outcome));
        ++outcomes[record.outcome];
        break;
      }
    }
    returns.push_back(ret);
    length += env->steps();
    record.episode_return = ret;
    record.length = env->steps();
    out.per_episode.push_back(std::move(record));
  }
  if (episodes > 0) {
    double mean = 0;
    for (double r : returns) mean += r;
    mean /= episodes;
    double var = 0;
    for (double r : returns) var += (r - mean) * (r - mean);
    out.return_mean = mean;
    out.return_std = std::sqrt(var / episodes);
    out.length_mean = length / episodes;
    for (const auto& [name, count] : outcomes) out.outcome_rates.push_back({name, static_cast<double>(count) / episodes});
  }
  return out;
}

void export_policy(const fs::path& dir, const TrainConfig& config, const rl::Learner& learner) {
  fs::create_directories(dir);
  const nn::Bytes parameters = nn::save_parameters(learner.model());
  rl::write_file_atomically(dir / "policy.hjnn", parameters);
  const bool normalised = config.learner.normalize_observations;
  nn::Bytes normalizer;
  if (normalised) {
    normalizer = rl::save_running_mean_std(learner.observation_statistics());
    rl::write_file_atomically(dir / "observation_normalizer.hjnn", normalizer);
  }
  const auto env = sim::make_environment(config.task);
  const auto& spec = env->spec();
  nlohmann::json manifest = {
      {"format", "hjarl-policy"},
      {"format_version", 1},
      {"run", config.name},
      {"algorithm", config.learner.algorithm},
      {"task", config.task.name},
      {"disturbance", std::string(sim::disturbance_kind_name(config.task.disturbance.kind))},
      {"policy_version", learner.version()},
      {"total_steps", learner.total_steps()},
      {"observation_names", spec.observation.names},
      {"action_names", spec.action.names},
      {"action_low", spec.action.low},
      {"action_high", spec.action.high},
      {"control_dt", spec.control_dt},
      {"parameters", "policy.hjnn"},
      // Loaders refuse files that do not match (a policy.hjnn copied from another run, a truncated copy).
      {"parameters_sha256", sha256_hex(parameters.data(), parameters.size())},
      {"observation_normalizer", normalised ? nlohmann::json("observation_normalizer.hjnn") : nlohmann::json(nullptr)},
      {"observation_normalizer_sha256",
       normalised ? nlohmann::json(sha256_hex(normalizer.data(), normalizer.size())) : nlohmann::json(nullptr)},
      {"observation_clip", config.learner.observation_clip},
      {"deterministic_action", "mean of the Gaussian policy, clipped to the action box by the environment"},
  };
  const std::string text = manifest.dump(2) + "\n";
  rl::write_file_atomically(dir / "manifest.json", {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});

  // RARL/RAP: each adversary in adversaries/<k>/, its action in [-1, 1]^k scaled to the disturbance bound.
  for (int k = 0; k < learner.num_adversaries(); ++k) {
    const fs::path adir = dir / "adversaries" / std::to_string(k);
    fs::create_directories(adir);
    rl::write_file_atomically(adir / "policy.hjnn", nn::save_parameters(learner.adversary_model(k)));
    const nlohmann::json adv = {
        {"format", "hjarl-adversary"},
        {"format_version", 1},
        {"run", config.name},
        {"algorithm", config.learner.algorithm},
        {"task", config.task.name},
        {"role", rl::adversary_role(k)},
        {"policy_version", learner.version()},
        {"observation_names", spec.observation.names},
        {"disturbance_names", spec.adversary.disturbance.names},
        {"disturbance_high", spec.adversary.disturbance.high},
        {"action_low", std::vector<double>(static_cast<std::size_t>(spec.adversary.disturbance.dim()), -1.0)},
        {"action_high", std::vector<double>(static_cast<std::size_t>(spec.adversary.disturbance.dim()), 1.0)},
        {"parameters", "policy.hjnn"},
        {"observation_normalizer", normalised ? nlohmann::json("../../observation_normalizer.hjnn") : nlohmann::json(nullptr)},
        {"deterministic_action", "clip(mean, -1, 1) x disturbance_high (ExternalDisturbance)"},
    };
    const std::string atext = adv.dump(2) + "\n";
    rl::write_file_atomically(adir / "manifest.json", {reinterpret_cast<const std::uint8_t*>(atext.data()), atext.size()});
  }
}

// ---- the all-in-one run ----

std::string stats_to_json_line(const rl::LearnerStatsData& s) {
  const auto named = [](const std::vector<rl::NamedValue>& values) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& v : values) j[v.name] = v.value;
    return j;
  };
  const auto finite_or_null = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  nlohmann::json j = {
      {"run_id", s.run_id},
      {"algorithm", s.algorithm},
      {"update", s.update},
      {"policy_version", s.policy_version},
      {"total_steps", s.total_steps},
      {"target_steps", s.target_steps},
      {"steps_per_second", s.steps_per_second},
      {"elapsed_seconds", s.elapsed_seconds},
      {"episode_return_mean", finite_or_null(s.episode_return_mean)},
      {"episode_length_mean", finite_or_null(s.episode_length_mean)},
      {"episodes", s.episodes},
      {"outcome_rates", named(s.outcome_rates)},
      {"losses", named(s.losses)},
      {"level_edges", s.level_edges},
      {"level_counts", s.level_counts},
      {"policy_lag_mean", s.policy_lag_mean},
      {"stale_steps_dropped", s.stale_steps_dropped},
      {"workers_alive", s.workers_alive},
      {"timings", named(s.timings)},
  };
  return j.dump();
}

namespace {

std::string worker_state_file(int w) { return "worker_" + std::to_string(w) + ".state"; }

}  // namespace

JsonLinesStatsSink::JsonLinesStatsSink(const fs::path& path, bool append)
    : out_(path, append ? std::ios::app : std::ios::trunc) {
  if (!out_) throw std::runtime_error("cannot write the stats log " + path.string());
}

void JsonLinesStatsSink::publish(const rl::LearnerStatsData& stats) {
  out_ << stats_to_json_line(stats) << '\n';
  out_.flush();
}

TrainResult train_in_process(const TrainConfig& config, const std::optional<fs::path>& resume, rl::StatsSink* progress,
                             const std::atomic<bool>* stop) {
  const auto started = std::chrono::steady_clock::now();
  TrainResult result;
  fs::create_directories(config.output_dir);
  rl::LearnerConfig lc = config.learner;
  lc.checkpoint_dir = config.output_dir / "checkpoints";
  if (!resume && fs::exists(lc.checkpoint_dir / "latest")) {
    if (!config.overwrite) {
      throw std::runtime_error(config.output_dir.string() + " already holds the checkpoints of a run: continue it with " +
                               "--resume " + lc.checkpoint_dir.string() + ", or start afresh with --set run.overwrite=true " +
                               "or another --out");
    }
    fs::remove_all(lc.checkpoint_dir);
  }

  rl::InProcessWeights weights;
  rl::InProcessExperienceQueue queue(config.queue_capacity > 0 ? config.queue_capacity
                                                                : static_cast<std::size_t>(2 * config.workers));
  result.stats_log = config.output_dir / "stats.jsonl";
  JsonLinesStatsSink log(result.stats_log, resume.has_value());
  // Sums the learner's update time over the run.
  struct UpdateTime final : rl::StatsSink {
    double seconds = 0;
    void publish(const rl::LearnerStatsData& s) override { seconds += s.timing("update_seconds"); }
  } update_time;
  logs::CsvStatsSink csv(config.output_dir / "stats.csv", resume.has_value());
  logs::TensorBoardStatsSink tensorboard(config.output_dir / "tensorboard");
  std::vector<rl::StatsSink*> sinks{&log, &csv, &tensorboard, &update_time};
  if (progress) sinks.push_back(progress);
  rl::FanOutStatsSink stats(sinks);

  const auto resolver = file_value_function_resolver(config.value_function_dir, config.solve_config);
  // Workers are built here, before any thread starts, so a missing value function fails at once with its message.
  std::vector<std::unique_ptr<RolloutWorker>> workers;
  for (int w = 0; w < config.workers; ++w) {
    RolloutWorkerConfig wc;
    wc.worker_index = w;
    wc.num_envs = config.envs_per_worker();
    wc.num_steps = static_cast<int>(lc.num_steps);
    wc.run_seed = lc.seed;
    wc.run_id = lc.run_id;
    wc.observation_clip = lc.observation_clip;
    wc.resend_after_seconds = config.resend_after_seconds;
    wc.adversaries = lc.adversary.count;
    workers.push_back(std::make_unique<RolloutWorker>(wc, config.task, resolver, weights, queue));
  }

  rl::Learner learner(lc, weights, queue, stats);
  if (resume) {
    learner.resume(*resume);
    for (int w = 0; w < config.workers; ++w) {
      const auto it = learner.resumed_extras().find(worker_state_file(w));
      if (it == learner.resumed_extras().end()) {
        spdlog::warn("resume: the checkpoint has no state of worker {}: it starts fresh episodes (the run will not "
                     "reproduce the uninterrupted one)", w);
        continue;
      }
      workers[static_cast<std::size_t>(w)]->restore_state(it->second);
    }
  }

  std::atomic<bool> workers_stop{false};
  std::atomic<bool> worker_failed{false};
  std::mutex error_mutex;
  std::string worker_error;
  learner.set_checkpoint_extras([&](std::uint64_t version) {
    rl::CheckpointExtras extras;
    for (int w = 0; w < config.workers; ++w) {
      std::optional<nn::Bytes> state;
      // Each worker starts the batch of the version just published at once (it was waiting for it).
      for (int tries = 0; tries < 600 && !state && !worker_failed.load(); ++tries) {
        state = workers[static_cast<std::size_t>(w)]->state_at_version(version, std::chrono::milliseconds(100));
      }
      if (!state) throw std::runtime_error("checkpoint: worker " + std::to_string(w) + " did not reach version " +
                                           std::to_string(version));
      extras[worker_state_file(w)] = std::move(*state);
    }
    return extras;
  });

  std::vector<std::thread> threads;
  for (auto& worker : workers) {
    threads.emplace_back([&, w = worker.get()] {
      try {
        w->run(workers_stop);
      } catch (const std::exception& e) {
        std::lock_guard lock(error_mutex);
        worker_error = w->config().sender_id() + ": " + e.what();
        worker_failed = true;
      }
    });
  }
  const auto shutdown = [&] {
    workers_stop = true;
    weights.close();
    queue.close();
    for (auto& t : threads) t.join();
    threads.clear();
  };
  try {
    result.updates = learner.run([&] { return worker_failed.load() || (stop && stop->load()); });
  } catch (...) {
    shutdown();
    throw;
  }
  shutdown();
  if (worker_failed) throw std::runtime_error("rollout worker failed: " + worker_error);

  result.last_stats = learner.last_stats();
  result.update_seconds = update_time.seconds;
  for (const auto& w : workers) result.sampling_seconds += w->sampling_seconds();
  if (!lc.checkpoint_dir.empty() && fs::exists(lc.checkpoint_dir / "latest")) {
    std::ifstream latest(lc.checkpoint_dir / "latest");
    std::string name;
    latest >> name;
    result.checkpoint = lc.checkpoint_dir / name;
  }
  result.policy_dir = config.output_dir / "policy";
  export_policy(result.policy_dir, config, learner);
  if (config.evaluation.episodes > 0) {
    // RARL/RAP: against the trained adversaries (episode i against adversary i mod K).
    std::vector<const nn::ActorCritic<float>*> adversaries;
    for (int k = 0; k < learner.num_adversaries(); ++k) adversaries.push_back(&learner.adversary_model(k));
    result.evaluation = evaluate_policy(config.task, resolver, learner.model(),
                                        lc.normalize_observations ? &learner.observation_statistics() : nullptr,
                                        lc.observation_clip, config.evaluation.episodes, config.evaluation.seed,
                                        adversaries);
    result.evaluation_log = config.output_dir / "evaluation.jsonl";
    std::ofstream eval_log(result.evaluation_log, std::ios::trunc);
    for (const auto& e : result.evaluation->per_episode) {
      eval_log << nlohmann::json{{"initial_state", e.initial_state}, {"return", e.episode_return}, {"length", e.length},
                                 {"outcome", e.outcome}}
                      .dump()
               << '\n';
    }
  }
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

}  // namespace hjarl::worker
