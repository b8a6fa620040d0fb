#include "hjarl/hj/value_function_source.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "hjarl/hj/solve_config.hpp"

namespace hjarl::hj {

void check_query(std::span<const double> states, int state_dim, const ValueQueryOptions& options,
                 bool system_has_levels) {
  if (state_dim <= 0) throw ValueQueryError("value function has no dimensions");
  if (states.empty()) throw ValueQueryError("empty batch: no states given");
  if (states.size() % static_cast<std::size_t>(state_dim) != 0)
    throw ValueQueryError("batch of " + std::to_string(states.size()) + " numbers is not a whole number of " +
                          std::to_string(state_dim) + "-dimensional states");
  const auto count = static_cast<std::int64_t>(states.size() / state_dim);
  if (count > kMaxQueryBatch)
    throw ValueQueryError("batch of " + std::to_string(count) + " states exceeds the limit of " +
                          std::to_string(kMaxQueryBatch));
  for (std::size_t i = 0; i < states.size(); ++i)
    if (!std::isfinite(states[i])) {
      std::ostringstream msg;
      msg << "state " << i / state_dim << ", entry " << i % state_dim << " is not finite (" << states[i] << ")";
      throw ValueQueryError(msg.str());
    }
  if (options.level) {
    if (!system_has_levels) throw ValueQueryError("a disturbance level was given, but the system has no levels");
    if (!std::isfinite(*options.level) || *options.level < 0)
      throw ValueQueryError("disturbance level " + std::to_string(*options.level) + " is not a finite level >= 0");
  }
}

LocalValueFunction::LocalValueFunction(const ValueFunction& vf)
    : info_(vf.info), interpolator_(vf.grid, vf.values), system_(system_of(vf.info)) {
  if (system_->state_dim() != vf.grid.ndim())
    throw ValueQueryError(info_.name + ": system " + info_.system + " has " + std::to_string(system_->state_dim()) +
                          " states, the grid " + std::to_string(vf.grid.ndim()) + " dimensions");
  state_f_.resize(vf.grid.ndim());
  has_levels_ = system_has_levels(info_.system);
}

const SystemModel& LocalValueFunction::system_at(std::optional<double> level) {
  if (!level || (info_.level && *level == *info_.level)) return *system_;
  auto& slot = systems_by_level_[*level];
  if (!slot) slot = make_system_from_json(info_.system, info_.parameters, *level);
  return *slot;
}

void LocalValueFunction::query(std::span<const double> states, const ValueQueryOptions& options,
                               ValueQueryResult& out) {
  const int nd = state_dim();
  check_query(states, nd, options, has_levels_);
  const auto count = static_cast<std::int64_t>(states.size() / nd);
  out.state_dim = nd;
  out.values.resize(count);
  out.gradients.resize(count * nd);
  out.in_bounds.resize(count);
  out.control_dim = options.optimal_control ? system_->control_dim() : 0;
  out.disturbance_dim = options.worst_disturbance ? system_->disturbance_dim() : 0;
  out.optimal_controls.resize(count * out.control_dim);
  out.worst_disturbances.resize(count * out.disturbance_dim);
  const SystemModel& disturbance_system = system_at(options.level);
  interpolator_.evaluate_batch(states.data(), count, out.values.data(), out.gradients.data(), out.in_bounds.data());
  if (out.control_dim == 0 && out.disturbance_dim == 0) return;
  for (std::int64_t i = 0; i < count; ++i) {
    const double* x = states.data() + i * nd;
    const float* gradient = out.gradients.data() + i * nd;
    for (int d = 0; d < nd; ++d) state_f_[d] = static_cast<float>(x[d]);
    if (out.control_dim) system_->optimal_control(state_f_.data(), gradient, &out.optimal_controls[i * out.control_dim]);
    if (out.disturbance_dim)
      disturbance_system.optimal_disturbance(state_f_.data(), gradient, &out.worst_disturbances[i * out.disturbance_dim]);
  }
}

}  // namespace hjarl::hj
