#pragma once
// Explicit ODE integration behind one small interface, so a task picks its integrator in its config.
//
// An Integrator advances y' = f(t, y) of one OdeSystem over [t, t + dt] in place. It keeps no history
// between calls: every call starts from the y it is given. That is what the environments need: their inputs
// (motor forces, disturbances) are held constant over a physics step and change between steps, so the
// right-hand side is discontinuous at every step boundary and a multistep or adaptive history would be
// wrong there anyway; states are also edited between calls (quaternion renormalisation, episode resets),
// and a reset is exact because nothing of the previous episode survives in the integrator.
#include <memory>
#include <span>
#include <string>

namespace hjarl::sim {

class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  virtual int dim() const = 0;
  // ydot = f(t, y); both have dim() entries. Must not allocate.
  virtual void rhs(double t, const double* y, double* ydot) = 0;
};

enum class IntegratorKind {
  rk4,           // classical fixed-step Runge-Kutta 4, written out here (no library)
  arkode_rk4,    // SUNDIALS ARKODE ERKStep, fixed step, the classical RK4 Butcher table (same arithmetic)
  arkode_erk,    // ARKODE ERKStep, adaptive step with error control (default table: order 4 embedded)
};

struct IntegratorConfig {
  IntegratorKind kind = IntegratorKind::rk4;
  int substeps = 1;               // fixed-step kinds: RK steps per advance() call
  double relative_tolerance = 1e-6;  // arkode_erk
  double absolute_tolerance = 1e-9;  // arkode_erk
};

// "rk4" | "arkode_rk4" | "arkode_erk"; throws std::invalid_argument listing the choices otherwise.
IntegratorKind integrator_kind(const std::string& name);
std::string integrator_name(IntegratorKind kind);

class Integrator {
 public:
  virtual ~Integrator() = default;
  // Advances system's state y (system.dim() entries) from time t to t + dt in place. Allocates nothing.
  // Throws std::runtime_error if the library reports a failure (e.g. too many adaptive steps).
  virtual void advance(double t, double dt, std::span<double> y) = 0;
  // Right-hand-side evaluations since construction (for overhead measurements).
  virtual long rhs_evaluations() const = 0;
};

// The integrator of `config` for `system` (held by reference: it must outlive the integrator). Buffers for
// system.dim() states are allocated here. Throws std::invalid_argument on bad settings (substeps < 1,
// non-positive tolerances), naming the setting.
std::unique_ptr<Integrator> make_integrator(OdeSystem& system, const IntegratorConfig& config);

}  // namespace hjarl::sim
