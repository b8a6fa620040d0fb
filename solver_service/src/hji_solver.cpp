#include "hjarl/hj/hji_solver.hpp"

#include <cmath>

namespace hjarl::hj {

std::uint64_t solver_memory_bytes(const Grid& grid, const SolverSettings& settings, const TimeSettings& time,
                                  bool has_avoid) {
  std::uint64_t arrays = 3;  // V0, V1 and the target l
  if (tableau(settings.time_integrator).stages == 3) ++arrays;
  if (has_avoid) ++arrays;
  if (time.convergence_tolerance > 0.0) ++arrays;
  if (time.save_interval > 0.0 && time.keep_slices)
    arrays += static_cast<std::uint64_t>(std::floor(time.horizon / time.save_interval + 1e-9)) + 1;
  return arrays * grid.bytes_per_array();
}

void validate(const SolverSettings& settings, const TimeSettings& time) {
  if (!(settings.cfl > 0.0 && settings.cfl <= 1.0))
    throw std::invalid_argument("solver: cfl must be in (0, 1], got " + std::to_string(settings.cfl));
  if (!(time.horizon > 0.0) || !std::isfinite(time.horizon))
    throw std::invalid_argument("solver: horizon must be positive and finite, got " + std::to_string(time.horizon));
  if (!(time.save_interval >= 0.0) || !std::isfinite(time.save_interval))
    throw std::invalid_argument("solver: save_interval must be >= 0, got " + std::to_string(time.save_interval));
  if (!(time.convergence_tolerance >= 0.0))
    throw std::invalid_argument("solver: convergence_tolerance must be >= 0");
  if (!(time.max_step >= 0.0) || !std::isfinite(time.max_step))
    throw std::invalid_argument("solver: max_step must be >= 0, got " + std::to_string(time.max_step));
  if (time.convergence_tolerance > 0.0 && time.save_interval <= 0.0)
    throw std::invalid_argument("solver: convergence_tolerance needs a save_interval (the interval it is checked over)");
}

}  // namespace hjarl::hj
