#include "hjarl/sim/arkode_integrator.hpp"

#include <arkode/arkode_butcher.h>
#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace hjarl::sim {

struct ArkodeIntegrator::Impl {
  OdeSystem* system = nullptr;
  IntegratorConfig config;
  SUNContext context = nullptr;
  N_Vector y = nullptr;
  void* memory = nullptr;
  long evaluations = 0;

  static int rhs(realtype t, N_Vector y, N_Vector ydot, void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    self->system->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    ++self->evaluations;
    return 0;
  }

  void check(int flag, const char* call) const {
    if (flag < 0) throw std::runtime_error(std::string("ARKODE ERKStep: ") + call + " failed with flag " + std::to_string(flag));
  }

  ~Impl() {
    if (memory) ERKStepFree(&memory);
    if (y) N_VDestroy(y);
    if (context) SUNContext_Free(&context);
  }
};

ArkodeIntegrator::ArkodeIntegrator(OdeSystem& system, const IntegratorConfig& config) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.system = &system;
  m.config = config;
  if (config.kind == IntegratorKind::rk4)
    throw std::invalid_argument("ArkodeIntegrator: kind rk4 is the plain integrator, not ARKODE");
  if (config.substeps < 1)
    throw std::invalid_argument("arkode: substeps must be >= 1, got " + std::to_string(config.substeps));
  if (!(config.relative_tolerance > 0) || !(config.absolute_tolerance > 0))
    throw std::invalid_argument("arkode_erk: relative_tolerance and absolute_tolerance must be > 0, got " +
                                std::to_string(config.relative_tolerance) + " and " +
                                std::to_string(config.absolute_tolerance));
  if (SUNContext_Create(nullptr, &m.context) != 0) throw std::runtime_error("SUNDIALS: SUNContext_Create failed");
  m.y = N_VNew_Serial(system.dim(), m.context);
  if (!m.y) throw std::runtime_error("SUNDIALS: N_VNew_Serial failed");
  N_VConst(0.0, m.y);
  m.memory = ERKStepCreate(&Impl::rhs, 0.0, m.y, m.context);
  if (!m.memory) throw std::runtime_error("ARKODE: ERKStepCreate failed");
  m.check(ERKStepSetUserData(m.memory, &m), "ERKStepSetUserData");
  if (config.kind == IntegratorKind::arkode_rk4) {
    // Classical RK4: c = (0, 1/2, 1/2, 1), A strictly lower triangular, b = (1/6, 1/3, 1/3, 1/6); no embedding.
    const realtype c[4] = {0.0, 0.5, 0.5, 1.0};
    const realtype a[16] = {0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 1.0, 0};
    const realtype b[4] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0};
    ARKodeButcherTable table = ARKodeButcherTable_Create(4, 4, 0, const_cast<realtype*>(c),
                                                         const_cast<realtype*>(a), const_cast<realtype*>(b), nullptr);
    if (!table) throw std::runtime_error("ARKODE: ARKodeButcherTable_Create failed");
    const int flag = ERKStepSetTable(m.memory, table);  // ERKStep keeps its own copy
    ARKodeButcherTable_Free(table);
    m.check(flag, "ERKStepSetTable");
  } else {
    m.check(ERKStepSStolerances(m.memory, config.relative_tolerance, config.absolute_tolerance), "ERKStepSStolerances");
    m.check(ERKStepSetMaxNumSteps(m.memory, 100000), "ERKStepSetMaxNumSteps");
  }
}

ArkodeIntegrator::~ArkodeIntegrator() = default;

long ArkodeIntegrator::rhs_evaluations() const { return impl_->evaluations; }

void ArkodeIntegrator::advance(double t, double dt, std::span<double> y) {
  Impl& m = *impl_;
  const auto n = static_cast<std::size_t>(N_VGetLength(m.y));
  if (y.size() != n)
    throw std::invalid_argument("arkode: state has " + std::to_string(y.size()) + " entries, the system " +
                                std::to_string(n));
  realtype* data = N_VGetArrayPointer(m.y);
  std::copy(y.begin(), y.end(), data);
  m.check(ERKStepReset(m.memory, t, m.y), "ERKStepReset");
  if (m.config.kind == IntegratorKind::arkode_rk4) m.check(ERKStepSetFixedStep(m.memory, dt / m.config.substeps), "ERKStepSetFixedStep");
  // The stop time makes the last step land on t + dt instead of stepping past it and interpolating back.
  m.check(ERKStepSetStopTime(m.memory, t + dt), "ERKStepSetStopTime");
  realtype reached = t;
  m.check(ERKStepEvolve(m.memory, t + dt, m.y, &reached, ARK_NORMAL), "ERKStepEvolve");
  std::copy(data, data + n, y.begin());
}

}  // namespace hjarl::sim
