#pragma once
// The `solve` configuration: a list of value functions, each a system, its parameters, a grid, a problem
// mode, time settings and solver settings, read strictly from YAML (configs/*.yaml).
//
//   output_dir: results/value_functions
//   memory_budget_gb: 16
//   value_functions:
//     - name: sig_1v1
//       system: sig_1v1
//       parameters: {attacker_speed: 1.0, defender_speed: 1.5, capture_radius: 0.1}
//       grid: {lo: [-1,-1,-1,-1], hi: [1,1,1,1], points: [45,45,45,45]}
//       mode: reach_avoid
//       time: {horizon: 2.5}
//       solver: {accuracy: medium}               # or spatial_scheme / time_integrator / dissipation / cfl
//       levels: [0.0, 0.5]  or  {from: 0.0, to: 2.0, count: 21}   # systems with disturbance levels only
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/grid.hpp"
#include "hjarl/hj/system_model.hpp"
#include "hjarl/hj/value_function.hpp"

namespace hjarl::hj {

struct ValueFunctionSpec {
  std::string name;
  std::shared_ptr<const SystemModel> system;
  Grid grid;
  ProblemMode mode = ProblemMode::brt;
  TimeSettings time;
  SolverSettings solver;
  std::optional<double> level;

  // Everything that determines the values, and its hash: equal hashes mean equal solves.
  nlohmann::json problem_json() const;
  std::string problem_hash() const;
  // Bytes the solve will hold in memory.
  std::uint64_t memory_bytes() const;
};

struct SolveConfig {
  std::filesystem::path output_dir = "results/value_functions";
  double memory_budget_gb = 16.0;
  std::vector<ValueFunctionSpec> value_functions;
};

// Throws config::ConfigError naming the key on any bad or unknown entry, and refuses a value
// function whose solve would exceed the memory budget (saying how much it would need).
SolveConfig read_solve_config(config::Document& doc);

// Solves one value function. `progress` is called after every time step.
ValueFunction solve_value_function(const ValueFunctionSpec& spec,
                                   const std::function<void(const SolveProgress&)>& progress = {});

// Grid nodes x time steps / seconds of a solve (0 when it took no measurable time).
double node_updates_per_second(const Grid& grid, const ValueFunctionInfo& info);

struct SolveOutcome {
  ValueFunctionInfo info;
  std::filesystem::path file;  // the .npy
  bool reused = false;
};

// dir/<name> when it holds a solve with the spec's problem hash that loads and verifies (unless `force`);
// otherwise solves, saves into dir and returns the new solve. `notice` hears why a file on disk was not
// reused (unreadable metadata, damaged values); a different problem hash is not worth a notice.
SolveOutcome solve_or_reuse(const ValueFunctionSpec& spec, const std::filesystem::path& dir, bool force,
                            const std::function<void(const SolveProgress&)>& progress = {},
                            const std::function<void(const std::string&)>& notice = {});

// The system of a loaded value function, rebuilt from its metadata.
std::unique_ptr<SystemModel> system_of(const ValueFunctionInfo& info);

}  // namespace hjarl::hj
