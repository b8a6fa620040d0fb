#include "hjarl/sim/rk4_integrator.hpp"

#include <stdexcept>
#include <string>

namespace hjarl::sim {

Rk4Integrator::Rk4Integrator(OdeSystem& system, int substeps) : system_(system), substeps_(substeps) {
  if (substeps < 1) throw std::invalid_argument("rk4: substeps must be >= 1, got " + std::to_string(substeps));
  const auto n = static_cast<std::size_t>(system.dim());
  k1_.resize(n);
  k2_.resize(n);
  k3_.resize(n);
  k4_.resize(n);
  tmp_.resize(n);
}

void Rk4Integrator::advance(double t, double dt, std::span<double> y) {
  const std::size_t n = k1_.size();
  if (y.size() != n)
    throw std::invalid_argument("rk4: state has " + std::to_string(y.size()) + " entries, the system " +
                                std::to_string(n));
  const double h = dt / substeps_;
  double* yy = y.data();
  for (int s = 0; s < substeps_; ++s) {
    const double ts = t + s * h;
    system_.rhs(ts, yy, k1_.data());
    for (std::size_t i = 0; i < n; ++i) tmp_[i] = yy[i] + 0.5 * h * k1_[i];
    system_.rhs(ts + 0.5 * h, tmp_.data(), k2_.data());
    for (std::size_t i = 0; i < n; ++i) tmp_[i] = yy[i] + 0.5 * h * k2_[i];
    system_.rhs(ts + 0.5 * h, tmp_.data(), k3_.data());
    for (std::size_t i = 0; i < n; ++i) tmp_[i] = yy[i] + h * k3_[i];
    system_.rhs(ts + h, tmp_.data(), k4_.data());
    for (std::size_t i = 0; i < n; ++i) yy[i] += h / 6.0 * (k1_[i] + 2.0 * k2_[i] + 2.0 * k3_[i] + k4_[i]);
  }
  evaluations_ += 4L * substeps_;
}

}  // namespace hjarl::sim
