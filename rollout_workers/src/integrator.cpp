#include "hjarl/sim/integrator.hpp"

#include <stdexcept>

#include "hjarl/sim/arkode_integrator.hpp"
#include "hjarl/sim/rk4_integrator.hpp"

namespace hjarl::sim {

IntegratorKind integrator_kind(const std::string& name) {
  if (name == "rk4") return IntegratorKind::rk4;
  if (name == "arkode_rk4") return IntegratorKind::arkode_rk4;
  if (name == "arkode_erk") return IntegratorKind::arkode_erk;
  throw std::invalid_argument("unknown integrator \"" + name + "\": expected one of rk4, arkode_rk4, arkode_erk");
}

std::string integrator_name(IntegratorKind kind) {
  switch (kind) {
    case IntegratorKind::rk4: return "rk4";
    case IntegratorKind::arkode_rk4: return "arkode_rk4";
    case IntegratorKind::arkode_erk: return "arkode_erk";
  }
  return "?";
}

std::unique_ptr<Integrator> make_integrator(OdeSystem& system, const IntegratorConfig& config) {
  if (config.kind == IntegratorKind::rk4) return std::make_unique<Rk4Integrator>(system, config.substeps);
  return std::make_unique<ArkodeIntegrator>(system, config);
}

}  // namespace hjarl::sim
