#include "hjarl/sim/basic_disturbances.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hjarl::sim {

void NoDisturbance::bind(const DisturbanceSpec&) {}

void NoDisturbance::disturbance(const DisturbanceQuery&, std::span<double> d) { std::fill(d.begin(), d.end(), 0.0); }

RandomDisturbance::RandomDisturbance(std::vector<double> half_width, double scale)
    : requested_(std::move(half_width)), scale_(scale) {
  if (!(scale > 0) || !std::isfinite(scale))
    throw std::invalid_argument("random disturbance: scale must be a finite number > 0, got " + std::to_string(scale));
  for (const double h : requested_)
    if (!(h >= 0) || !std::isfinite(h))
      throw std::invalid_argument("random disturbance: half_width entries must be finite and >= 0, got " +
                                  std::to_string(h));
}

void RandomDisturbance::bind(const DisturbanceSpec& spec) {
  const int n = spec.disturbance.dim();
  if (!requested_.empty() && static_cast<int>(requested_.size()) != n)
    throw std::invalid_argument("random disturbance: half_width has " + std::to_string(requested_.size()) +
                                " entries, " + spec.task + " takes " + std::to_string(n) + " disturbance components");
  half_width_.resize(n);
  for (int i = 0; i < n; ++i) half_width_[i] = requested_.empty() ? scale_ * spec.disturbance.high[i] : requested_[i];
}

void RandomDisturbance::disturbance(const DisturbanceQuery&, std::span<double> d) {
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = stream_.uniform(-half_width_[i], half_width_[i]);
}

ConstantDisturbance::ConstantDisturbance(std::vector<double> value) : value_(std::move(value)) {
  for (const double v : value_)
    if (!std::isfinite(v)) throw std::invalid_argument("constant disturbance: value entries must be finite");
}

void ConstantDisturbance::bind(const DisturbanceSpec& spec) {
  if (static_cast<int>(value_.size()) != spec.disturbance.dim())
    throw std::invalid_argument("constant disturbance: value has " + std::to_string(value_.size()) + " entries, " +
                                spec.task + " takes " + std::to_string(spec.disturbance.dim()) +
                                " disturbance components");
}

void ConstantDisturbance::disturbance(const DisturbanceQuery&, std::span<double> d) {
  std::copy(value_.begin(), value_.end(), d.begin());
}

}  // namespace hjarl::sim
