#pragma once
// A solved value function: its grid, its float32 values and the metadata that says what it is.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hjarl/hj/grid.hpp"

namespace hjarl::hj {

struct ValueFunctionInfo {
  std::string name;              // e.g. "sig_1v1"
  std::string system;            // registered system name, e.g. "sig_1v1"
  nlohmann::json parameters;     // the system's parameters (speeds, radii, bounds...)
  std::string mode;              // "brs" | "brt" | "reach_avoid" | "max_over_time"
  double horizon = 0.0;          // seconds of backward time that were solved (or reached at convergence)
  nlohmann::json scheme;         // solver settings (spatial scheme, time integrator, dissipation, cfl...)
  std::optional<double> level;   // disturbance level, when the problem has one
  std::vector<double> slice_times;  // times of the saved slices (empty when none were saved)
  bool converged = false;        // run-to-convergence stopped on the tolerance
  std::int64_t steps = 0;        // time steps taken
  double seconds = 0.0;          // wall-clock seconds of the solve
  // SHA-256 (hex) of the canonical JSON of everything that determines the values (system, parameters,
  // grid, mode, horizon, scheme, level, targets). Two solves with the same problem_hash are the same solve.
  std::string problem_hash;
};

struct ValueFunction {
  Grid grid;
  std::vector<float> values;                // grid.size() values, row-major
  std::vector<std::vector<float>> slices;   // one per info.slice_times entry, each grid.size()
  ValueFunctionInfo info;
};

}  // namespace hjarl::hj
