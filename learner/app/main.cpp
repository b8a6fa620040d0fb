// hjarl: the all-in-one training command. `main` parses the command line, builds the run from the config
// (hjarl_worker's training.hpp), routes SIGINT/SIGTERM to a stop flag (the run then checkpoints and exits) and
// prints; everything else lives in the libraries.
//
//   hjarl train --config configs/train/sig_hjarl.yaml [--set ppo.learning_rate=1e-4] [--resume DIR]
//               [--out DIR] [--seed N] [--total-steps N] [--workers N]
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
#include "hjarl/worker/training.hpp"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto s = static_cast<long long>(seconds + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%lld:%02lld:%02lld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

// One line per update on stderr (rewritten in place on a terminal): steps, throughput, return, the task's
// outcome rate, ETA.
class ProgressLine final : public hjarl::rl::StatsSink {
 public:
  // outcome: the outcome whose rate is shown ("captured" in the games, "crashed" for the quadrotor), or empty.
  explicit ProgressLine(std::string outcome) : outcome_(std::move(outcome)), tty_(isatty(fileno(stderr)) != 0) {}
  void publish(const hjarl::rl::LearnerStatsData& s) override {
    const double eta = s.steps_per_second > 0 ? (static_cast<double>(s.target_steps) - static_cast<double>(s.total_steps)) /
                                                    s.steps_per_second
                                              : NAN;
    const double rate = s.outcome_rate(outcome_);
    char rate_text[64] = "";
    if (!outcome_.empty()) std::snprintf(rate_text, sizeof(rate_text), "  %s %.3f", outcome_.c_str(), std::isnan(rate) ? 0.0 : rate);
    std::fprintf(stderr, "%supdate %llu  steps %llu/%llu (%.1f%%)  %.0f steps/s  return %.1f%s  kl %.4f  ETA %s%s",
                 tty_ ? "\r\033[K" : "", static_cast<unsigned long long>(s.update),
                 static_cast<unsigned long long>(s.total_steps), static_cast<unsigned long long>(s.target_steps),
                 100.0 * static_cast<double>(s.total_steps) / static_cast<double>(std::max<std::uint64_t>(1, s.target_steps)),
                 s.steps_per_second, s.episode_return_mean, rate_text, s.loss("approx_kl"),
                 format_duration(eta).c_str(), tty_ ? "" : "\n");
    std::fflush(stderr);
  }
  void finish() {
    if (tty_) std::fputc('\n', stderr);
  }

 private:
  std::string outcome_;
  bool tty_;
};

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
  CLI11_PARSE(app, argc, argv);
  // Logs and the progress line on stderr; stdout carries only the summary (where things went, the figures).
  spdlog::set_default_logger(spdlog::stderr_color_mt("hjarl"));

  try {
    auto doc = hjarl::config::load_file(config_path);
    // Every flag is a key: the dedicated flags first, so an explicit --set of the same key wins.
    if (!out.empty()) doc.set("run.output_dir", "\"" + out + "\"");
    if (seed) doc.set("run.seed", std::to_string(*seed));
    if (total_steps) doc.set("run.total_steps", std::to_string(*total_steps));
    if (workers) doc.set("run.workers", std::to_string(*workers));
    for (const auto& o : overrides) doc.apply_override(o);
    const hjarl::worker::TrainConfig config = hjarl::worker::read_train_config(doc);

    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    ProgressLine progress(config.task.name.rfind("reach_avoid", 0) == 0 ? "captured"
                          : config.task.name == "quadrotor"           ? "crashed"
                                                                      : "");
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
