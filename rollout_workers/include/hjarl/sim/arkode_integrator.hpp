#pragma once
// SUNDIALS ARKODE ERKStep (explicit Runge-Kutta) behind the Integrator interface.
//
// Fixed step (IntegratorKind::arkode_rk4): the classical RK4 Butcher table, `substeps` steps per advance(),
// so it computes what Rk4Integrator computes through the library's machinery (N_Vector operations, step
// bookkeeping): the difference in run time is SUNDIALS' overhead. Adaptive (arkode_erk): ERKStep's default
// embedded order-4 table with relative/absolute tolerances; the first step size is re-estimated after every
// reset, which is what each physics step (a new constant input) costs.
//
// Every advance() calls ERKStepReset with the given (t, y): no step history crosses a call, so resets are
// exact. SUNDIALS headers stay in the .cpp (the context and vectors live behind a pointer).
#include <memory>

#include "hjarl/sim/integrator.hpp"

namespace hjarl::sim {

class ArkodeIntegrator final : public Integrator {
 public:
  ArkodeIntegrator(OdeSystem& system, const IntegratorConfig& config);
  ~ArkodeIntegrator() override;
  ArkodeIntegrator(const ArkodeIntegrator&) = delete;
  ArkodeIntegrator& operator=(const ArkodeIntegrator&) = delete;
  void advance(double t, double dt, std::span<double> y) override;
  long rhs_evaluations() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hjarl::sim
