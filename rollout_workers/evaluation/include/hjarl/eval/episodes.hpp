#pragma once
// Episode statistics of a deterministic policy under a named evaluation disturbance (the paper's quadrotor table,
// REFERENCE.md 3: 10 episodes x 3 seeds, mean +- std of the episode length, max 1000).
//
// Disturbance names:
//   task             the task file's own disturbance, unchanged
//   none             no disturbance
//   random           quadrotor: uniform torques +-1.2 x 5.3e-3 N m on roll and pitch, fresh every physics step;
//                    other tasks: uniform over the task's disturbance bound
//   constant         quadrotor: the paper's wind (0.003, 0.003, 0) N m; other tasks: `value` must be given
//   hj_random_level  the paper's "random HJ": a level drawn uniformly per episode from the task's levels, then the
//                    HJ worst case of that level (hjarl_sim's hj_uniform), with the task's value function and levels
// `value` (optional) replaces the constant's value or the random half-widths.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "hjarl/eval/metrics.hpp"
#include "hjarl/eval/policy.hpp"
#include "hjarl/sim/task_config.hpp"

namespace hjarl::eval {

inline constexpr std::string_view kEvaluationDisturbances[] = {"task", "none", "random", "constant", "hj_random_level"};

// The task with its disturbance replaced by the named one. Throws std::invalid_argument naming the disturbance and
// what is missing (an unknown name, a constant without a value, hj_random_level on a task without HJ levels).
sim::TaskConfig with_evaluation_disturbance(sim::TaskConfig task, std::string_view name,
                                            const std::vector<double>& value = {});

struct EpisodesConfig {
  int episodes = 10;             // per seed
  int seeds = 3;
  std::uint64_t first_seed = 0;  // seed s = first_seed + k draws from RandomStream::for_stream(s, 0)
};

struct EpisodeRecord {
  std::uint64_t seed = 0;
  int episode = 0;
  int length = 0;
  double episode_return = 0;
  std::string outcome;
  double level = NAN;  // the disturbance level of the episode (HJ sources)
};

struct EpisodesResult {
  std::string task, disturbance, policy;
  EpisodesConfig config;
  std::vector<EpisodeRecord> episodes;  // seed-major, in order
  MeanStd length, episode_return;       // over every episode of every seed (population std)
  std::vector<MeanStd> length_per_seed, return_per_seed;
  std::map<std::string, int> outcomes;
  double seconds = 0;
};

// Plays config.seeds x config.episodes episodes one after another in one environment per seed (the seed's stream
// draws every initial state and disturbance stream in turn, as worker::evaluate_policy). `disturbance_name` is
// only recorded. progress(done, total) after each episode.
EpisodesResult run_episodes(const sim::TaskConfig& task, const sim::ValueFunctionResolver& resolver, Defender& policy,
                            const EpisodesConfig& config, const std::string& disturbance_name = "task",
                            const std::function<void(int, int)>& progress = {});

nlohmann::json to_json(const EpisodesResult& result);

}  // namespace hjarl::eval
