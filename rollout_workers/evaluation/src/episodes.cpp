#include "hjarl/eval/episodes.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

namespace hjarl::eval {

sim::TaskConfig with_evaluation_disturbance(sim::TaskConfig task, std::string_view name, const std::vector<double>& value) {
  using sim::DisturbanceKind;
  sim::DisturbanceConfig& d = task.disturbance;
  const bool quadrotor = task.name == "quadrotor";
  const std::string what = "disturbance \"" + std::string(name) + "\"";
  if (name == "task") {
    if (!value.empty()) throw std::invalid_argument(what + " takes no value (it is the task file's own)");
    return task;
  }
  if (name == "none") {
    if (!value.empty()) throw std::invalid_argument(what + " takes no value");
    d = {};
    d.kind = DisturbanceKind::none;
  } else if (name == "random") {
    d = {};
    d.kind = DisturbanceKind::random;
    // REFERENCE.md 3: +-1.2 x the control torque bound 5.3e-3 N m on roll and pitch, none on yaw.
    if (!value.empty()) d.half_width = value;
    else if (quadrotor) d.half_width = {1.2 * 5.3e-3, 1.2 * 5.3e-3, 0.0};
  } else if (name == "constant") {
    d = {};
    d.kind = DisturbanceKind::constant;
    if (!value.empty()) d.value = value;
    else if (quadrotor) d.value = {0.003, 0.003, 0.0};  // REFERENCE.md 3: the paper's wind
    else throw std::invalid_argument(what + " of task " + task.name + " needs a value (--disturbance-value)");
  } else if (name == "hj_random_level") {
    if (!value.empty()) throw std::invalid_argument(what + " takes no value");
    if (d.kind != DisturbanceKind::hj && d.kind != DisturbanceKind::hj_boltzmann && d.kind != DisturbanceKind::hj_uniform) {
      throw std::invalid_argument(what + " needs a task whose disturbance names an HJ value function and its levels "
                                  "(kind hj, hj_boltzmann or hj_uniform); task " + task.name + " has kind " +
                                  std::string(sim::disturbance_kind_name(d.kind)));
    }
    d.kind = DisturbanceKind::hj_uniform;  // keeps value_function, levels and shared_value_function
  } else {
    std::string known;
    for (const auto k : kEvaluationDisturbances) known += (known.empty() ? "" : ", ") + std::string(k);
    throw std::invalid_argument("unknown " + what + " (known: " + known + ")");
  }
  if (const int dim = sim::disturbance_dim(task); !value.empty() && static_cast<int>(value.size()) != dim) {
    throw std::invalid_argument(what + ": value has " + std::to_string(value.size()) + " entries, task " + task.name +
                                " has a " + std::to_string(dim) + "-dimensional disturbance");
  }
  return task;
}

EpisodesResult run_episodes(const sim::TaskConfig& task, const sim::ValueFunctionResolver& resolver, Defender& policy,
                            const EpisodesConfig& config, const std::string& disturbance_name,
                            const std::function<void(int, int)>& progress) {
  if (config.episodes < 1 || config.seeds < 1) {
    throw std::invalid_argument("run_episodes: episodes and seeds must be >= 1 (got " + std::to_string(config.episodes) +
                                " and " + std::to_string(config.seeds) + ")");
  }
  const auto started = std::chrono::steady_clock::now();
  EpisodesResult out;
  out.task = task.name;
  out.disturbance = disturbance_name;
  out.policy = policy.name();
  out.config = config;
  sim::ValueFunctionCache cache(resolver);
  const int total = config.episodes * config.seeds;
  std::vector<double> lengths, returns;
  for (int k = 0; k < config.seeds; ++k) {
    const std::uint64_t seed = config.first_seed + static_cast<std::uint64_t>(k);
    // A fresh environment and source per seed: a seed's episodes do not depend on which seeds ran before.
    auto env = sim::make_environment(task, cache);
    auto source = sim::make_disturbance(task, cache);
    env->set_disturbance(source.get());
    sim::RandomStream stream = sim::RandomStream::for_stream(seed, 0);
    std::vector<float> obs(static_cast<std::size_t>(env->spec().observation.dim()));
    std::vector<float> action(static_cast<std::size_t>(env->spec().action.dim()));
    std::vector<double> seed_lengths, seed_returns;
    for (int e = 0; e < config.episodes; ++e) {
      env->reset(stream, obs);
      EpisodeRecord rec;
      rec.seed = seed;
      rec.episode = e;
      for (;;) {
        policy.act(obs, env->state(), action);
        const sim::StepResult r = env->step(action, obs);
        rec.episode_return += r.reward;
        if (r.terminated || r.truncated) {
          rec.outcome = std::string(sim::outcome_name(r.info.outcome));
          rec.level = r.info.disturbance_level;
          break;
        }
      }
      rec.length = env->steps();
      ++out.outcomes[rec.outcome];
      seed_lengths.push_back(rec.length);
      seed_returns.push_back(rec.episode_return);
      out.episodes.push_back(rec);
      if (progress) progress(static_cast<int>(out.episodes.size()), total);
    }
    out.length_per_seed.push_back(mean_std(seed_lengths));
    out.return_per_seed.push_back(mean_std(seed_returns));
    lengths.insert(lengths.end(), seed_lengths.begin(), seed_lengths.end());
    returns.insert(returns.end(), seed_returns.begin(), seed_returns.end());
  }
  out.length = mean_std(lengths);
  out.episode_return = mean_std(returns);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return out;
}

nlohmann::json to_json(const EpisodesResult& r) {
  const auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  const auto ms = [&](const MeanStd& m) { return nlohmann::json{{"mean", num(m.mean)}, {"std", num(m.std)}, {"n", m.n}}; };
  nlohmann::json per_seed = nlohmann::json::array();
  for (std::size_t k = 0; k < r.length_per_seed.size(); ++k) {
    per_seed.push_back({{"seed", r.config.first_seed + k}, {"length", ms(r.length_per_seed[k])},
                        {"return", ms(r.return_per_seed[k])}});
  }
  nlohmann::json episodes = nlohmann::json::array();
  for (const auto& e : r.episodes) {
    episodes.push_back({{"seed", e.seed}, {"episode", e.episode}, {"length", e.length}, {"return", e.episode_return},
                        {"outcome", e.outcome}, {"level", num(e.level)}});
  }
  return {
      {"kind", "episodes"},
      {"task", r.task},
      {"disturbance", r.disturbance},
      {"policy", r.policy},
      {"episodes_per_seed", r.config.episodes},
      {"seeds", r.config.seeds},
      {"first_seed", r.config.first_seed},
      {"length", ms(r.length)},
      {"return", ms(r.episode_return)},
      {"outcomes", r.outcomes},
      {"per_seed", per_seed},
      {"per_episode", episodes},
      {"seconds", r.seconds},
  };
}

}  // namespace hjarl::eval
