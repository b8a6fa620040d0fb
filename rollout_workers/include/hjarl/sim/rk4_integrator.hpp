#pragma once
// Classical fixed-step Runge-Kutta 4: y_{n+1} = y_n + h/6 (k1 + 2 k2 + 2 k3 + k4), `substeps` steps per
// advance(). Four right-hand sides per step and a few vector updates; the workspace is allocated once.
#include <vector>

#include "hjarl/sim/integrator.hpp"

namespace hjarl::sim {

class Rk4Integrator final : public Integrator {
 public:
  Rk4Integrator(OdeSystem& system, int substeps = 1);
  void advance(double t, double dt, std::span<double> y) override;
  long rhs_evaluations() const override { return evaluations_; }

 private:
  OdeSystem& system_;
  int substeps_;
  std::vector<double> k1_, k2_, k3_, k4_, tmp_;
  long evaluations_ = 0;
};

}  // namespace hjarl::sim
