#pragma once
// A type-erased view of a registered system, so configuration, files, queries and the CLI pick a
// system by name at run time while the solver's inner loop stays a template over the concrete type.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/grid.hpp"
#include "hjarl/hj/hji_solver.hpp"
#include "hjarl/hj/reachability_problem.hpp"
#include "hjarl/hj/solver_settings.hpp"

namespace hjarl::hj {

class SystemModel {
 public:
  virtual ~SystemModel() = default;
  virtual const std::string& name() const = 0;
  virtual int state_dim() const = 0;
  virtual int control_dim() const = 0;
  virtual int disturbance_dim() const = 0;
  virtual std::vector<std::string> state_names() const = 0;
  // Dimensions that are angles and must be periodic on a grid.
  virtual std::vector<bool> periodic_dims() const = 0;
  // The parameters as parsed (defaults filled in): metadata of every value function of this system.
  virtual const nlohmann::json& parameters() const = 0;
  // Terminal function l (negative inside the target) and, when the system has one, the avoid function g.
  virtual double target(const double* x) const = 0;
  virtual bool has_avoid() const = 0;
  virtual double avoid(const double* x) const = 0;
  // Value-gradient -> inputs and the Hamiltonian at one state (float, as in the solver).
  virtual void optimal_control(const float* x, const float* p, float* u) const = 0;
  virtual void optimal_disturbance(const float* x, const float* p, float* d) const = 0;
  virtual float hamiltonian(const float* x, const float* p) const = 0;
  virtual void dynamics(const float* x, const float* u, const float* d, float* xdot) const = 0;
  // Bumped when a system's numerics change the values it solves to with unchanged parameters (its closed-form
  // dissipation bounds, say): value functions of an older revision are then solved again, not reused.
  virtual int numerics_revision() const { return 1; }
  virtual SolveResult solve(const Grid& grid, const ReachabilityProblem& problem, const SolverSettings& settings,
                            const TimeSettings& time,
                            const std::function<void(const SolveProgress&)>& progress) const = 0;
};

// Builds a registered system from its parameters (a config map; missing keys take the documented
// defaults, unknown keys are errors). `level` scales the disturbance set of systems that have levels
// (quadrotor_6d); giving it to other systems is an error.
std::unique_ptr<SystemModel> make_system(std::string_view name, const config::Node* parameters,
                                         std::optional<double> level = std::nullopt);
// Same, from the JSON form stored in a value function's metadata.
std::unique_ptr<SystemModel> make_system_from_json(std::string_view name, const nlohmann::json& parameters,
                                                   std::optional<double> level = std::nullopt);
std::vector<std::string> system_names();
// Whether a registered system takes disturbance levels (false for unknown names).
bool system_has_levels(std::string_view name);

}  // namespace hjarl::hj
