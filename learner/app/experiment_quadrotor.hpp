#pragma once
// hjarl experiment quadrotor: the paper's quadrotor table (REFERENCE.md 3). Solves (or reuses) the 21 value
// functions of configs/quadrotor.yaml, trains (or reuses) each method from configs/train/quadrotor_<method>.yaml
// with the same budget and seed, flies each deterministic policy N episodes x S seeds under the random-HJ, random
// and constant disturbances, and writes REPORT.md (the table beside the paper's), experiment.json, the episodes
// and the learning curves PNG. Resumable: finished solves, runs and evaluations are reused.
#include <atomic>
#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

namespace hjarl::app {

struct QuadrotorOptions {
  std::int64_t steps = 10'000'000;
  std::string methods = "hjarl,ppo,rarl,rap";
  std::uint64_t seed = 1;
  std::string out = "results/quadrotor";
  std::string configs = "configs/train";
  std::string value_functions = "results/value_functions";
  std::string solve_config = "configs/quadrotor.yaml";
  int episodes = 10;               // per evaluation seed (the paper: 10)
  int eval_seeds = 3;              // the paper: 3
  std::uint64_t first_eval_seed = 1000;
  int workers = 0;                 // 0: the config's
};

// The `quadrotor` subcommand of `experiment`, its options bound to `o`.
CLI::App* add_quadrotor_command(CLI::App& experiment, QuadrotorOptions& o);
// The command line that reproduces a run with these options (recorded in experiment.json).
std::string quadrotor_command_line(const QuadrotorOptions& o);
int run_quadrotor_experiment(const QuadrotorOptions& o, const std::string& command, const std::atomic<bool>* stop);

}  // namespace hjarl::app
