// hjarl: the umbrella command. `main` parses the command line, builds the run from the config
// (hjarl_worker's training.hpp), routes SIGINT/SIGTERM to a stop flag (the run then checkpoints and exits) and
// prints; everything else lives in the libraries.
//
//   hjarl train --config configs/train/sig_hjarl.yaml [--set ppo.learning_rate=1e-4] [--resume DIR]
//               [--out DIR] [--seed N] [--total-steps N] [--workers N]
//   hjarl eval capture-map|critic-map|episodes ...      (hjarl_eval's cli.hpp; `hjarl-eval` is an alias)
//   hjarl experiment reach-avoid-sig [--steps N] [--methods hjarl,ppo,rarl,rap] [--seed S] [--out DIR]
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "hjarl/common/config.hpp"
#include "hjarl/eval/cli.hpp"
#include "hjarl/worker/training.hpp"
#include "experiment.hpp"
#include "progress.hpp"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hjarl: train robust policies against Hamilton-Jacobi reachability-guided disturbances"};
  app.require_subcommand(1);
  auto* train = app.add_subcommand("train", "Train in one process: the learner and the rollout workers as threads");
  std::string config_path;
  std::vector<std::string> overrides;
  std::string resume, out;
  std::optional<std::uint64_t> seed;
  std::optional<std::int64_t> total_steps;
  std::optional<int> workers;
  train->add_option("--config,-c", config_path, "Experiment YAML (configs/train/*.yaml)")->required();
  train->add_option("--set", overrides, "Override a config key, e.g. --set ppo.learning_rate=1e-4");
  train->add_option("--resume", resume, "Continue from a checkpoint folder or a run's checkpoints/ directory");
  train->add_option("--out,-o", out, "Output folder (run.output_dir)");
  train->add_option("--seed", seed, "Run seed (run.seed)");
  train->add_option("--total-steps", total_steps, "Environment steps to train for (run.total_steps)");
  train->add_option("--workers", workers, "Rollout worker threads (run.workers)");
  auto* eval_cmd = app.add_subcommand("eval", "Evaluate a policy: capture maps, critic maps, episode statistics");
  eval_cmd->require_subcommand(1);
  const auto eval_commands = hjarl::eval::add_eval_commands(*eval_cmd);
  const auto experiment_commands = hjarl::app::add_experiment_commands(app);
  CLI11_PARSE(app, argc, argv);
  if (eval_cmd->parsed()) return eval_commands->run("hjarl eval");
  // Logs and the progress line on stderr; stdout carries only the summary (where things went, the figures).
  spdlog::set_default_logger(spdlog::stderr_color_mt("hjarl"));
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (experiment_commands->parsed()) return experiment_commands->run(&g_stop);

  try {
    auto doc = hjarl::config::load_file(config_path);
    // Every flag is a key: the dedicated flags first, so an explicit --set of the same key wins.
    if (!out.empty()) doc.set("run.output_dir", "\"" + out + "\"");
    if (seed) doc.set("run.seed", std::to_string(*seed));
    if (total_steps) doc.set("run.total_steps", std::to_string(*total_steps));
    if (workers) doc.set("run.workers", std::to_string(*workers));
    for (const auto& o : overrides) doc.apply_override(o);
    const hjarl::worker::TrainConfig config = hjarl::worker::read_train_config(doc);
    hjarl::app::ProgressLine progress(hjarl::app::progress_outcome(config.task.name));
    spdlog::info("training {} ({} on {}): {} steps, {} workers x {} envs x {} steps per update, output {}", config.name,
                 config.learner.algorithm, config.task.name, config.learner.total_steps, config.workers,
                 config.envs_per_worker(), config.learner.num_steps, config.output_dir.string());
    const auto result = hjarl::worker::train_in_process(
        config, resume.empty() ? std::nullopt : std::optional<std::filesystem::path>(resume), &progress, &g_stop);
    progress.finish();
    if (g_stop) spdlog::warn("stopped by signal after update {}", result.last_stats.update);
    std::printf("checkpoint: %s\n", result.checkpoint.string().c_str());
    std::printf("stats log:  %s\n", result.stats_log.string().c_str());
    std::printf("policy:     %s (policy.hjnn, manifest.json%s)\n", result.policy_dir.string().c_str(),
                config.learner.normalize_observations ? ", observation_normalizer.hjnn" : "");
    std::printf("wall time:  %.1f s for %lld updates (%llu steps in total)\n", result.wall_seconds,
                static_cast<long long>(result.updates), static_cast<unsigned long long>(result.last_stats.total_steps));
    std::printf("time:       sampling %.1f s (workers' sum), PPO updates %.1f s\n", result.sampling_seconds,
                result.update_seconds);
    if (result.evaluation) {
      const auto& e = *result.evaluation;
      std::printf("evaluation: %d deterministic episodes, return %.2f +- %.2f, length %.1f", e.episodes, e.return_mean,
                  e.return_std, e.length_mean);
      for (const auto& r : e.outcome_rates) std::printf(", %s %.3f", r.name.c_str(), r.value);
      std::printf("\n            per episode: %s\n", result.evaluation_log.string().c_str());
    }
    return g_stop ? 130 : 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
