#pragma once
// What rollout workers and the robot bridge ask of a value function, wherever it lives: a file or a
// downloaded snapshot interpolated in this process (LocalValueFunction, here), or the solver service over
// DDS (the remote client beside the service). Same questions, same answers, in every mode.
//
// A query is a batch of states; the answer holds, per state, the interpolated value and gradient, whether
// the state was inside the grid (outside states are clamped onto it), and, when asked, the optimal control
// and the worst-case disturbance that the gradient implies. For systems with disturbance levels the
// disturbance may be asked at another level than the value function's own (the disturbance set scales).
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <vector>

#include "hjarl/hj/interpolation.hpp"
#include "hjarl/hj/system_model.hpp"
#include "hjarl/hj/value_function.hpp"

namespace hjarl::hj {

// A query that cannot be answered: wrong state dimension, non-finite entries, an oversize batch, a level
// on a system without levels, or (remote) an unknown name, a service error or a timeout. The message says which.
class ValueQueryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ValueQueryOptions {
  bool optimal_control = false;
  bool worst_disturbance = false;
  // Level of the disturbance set for worst_disturbance (systems with levels only); default: the value
  // function's own level.
  std::optional<double> level{};
};

// Reused across queries: resizing to the same batch size allocates nothing.
struct ValueQueryResult {
  int state_dim = 0;
  int control_dim = 0;      // set when optimal_control was asked
  int disturbance_dim = 0;  // set when worst_disturbance was asked
  std::vector<float> values;              // count
  std::vector<float> gradients;           // count x state_dim
  std::vector<std::uint8_t> in_bounds;    // count (1: inside the grid)
  std::vector<float> optimal_controls;    // count x control_dim
  std::vector<float> worst_disturbances;  // count x disturbance_dim
  std::int64_t count() const { return static_cast<std::int64_t>(values.size()); }
};

class ValueFunctionSource {
 public:
  virtual ~ValueFunctionSource() = default;
  virtual const ValueFunctionInfo& info() const = 0;
  virtual const Grid& grid() const = 0;
  int state_dim() const { return grid().ndim(); }
  // states: count x state_dim, row-major. Throws ValueQueryError; `out` is unspecified after a throw.
  virtual void query(std::span<const double> states, const ValueQueryOptions& options, ValueQueryResult& out) = 0;
};

// Largest batch one query may carry (both locally and over the wire, so the modes agree).
inline constexpr std::int64_t kMaxQueryBatch = 1 << 20;

// Validates a query against a value function's grid and system: batch shape and size, finite entries,
// level use. Throws ValueQueryError naming the first problem (e.g. "state 3, entry 1 is nan").
void check_query(std::span<const double> states, int state_dim, const ValueQueryOptions& options,
                 bool system_has_levels);

// A value function interpolated in this process. Thread-safe for concurrent queries only through
// separate instances (the disturbance-level systems are built lazily); copies share the table.
class LocalValueFunction final : public ValueFunctionSource {
 public:
  explicit LocalValueFunction(const ValueFunction& vf);
  const ValueFunctionInfo& info() const override { return info_; }
  const Grid& grid() const override { return interpolator_.grid(); }
  const ValueInterpolator& interpolator() const { return interpolator_; }
  const SystemModel& system() const { return *system_; }
  void query(std::span<const double> states, const ValueQueryOptions& options, ValueQueryResult& out) override;

 private:
  const SystemModel& system_at(std::optional<double> level);

  ValueFunctionInfo info_;
  ValueInterpolator interpolator_;
  std::shared_ptr<const SystemModel> system_;
  bool has_levels_ = false;
  std::map<double, std::shared_ptr<const SystemModel>> systems_by_level_;
  std::vector<float> state_f_;  // one state as float, for the input maps
};

}  // namespace hjarl::hj
