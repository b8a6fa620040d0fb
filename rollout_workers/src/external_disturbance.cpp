#include "hjarl/sim/external_disturbance.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hjarl::sim {

void ExternalDisturbance::bind(const DisturbanceSpec& spec) {
  const int n = spec.disturbance.dim();
  action_.assign(n, 0.0f);
  high_ = spec.disturbance.high;
  last_observation_.assign(spec.observation_dim, 0.0f);
}

void ExternalDisturbance::set_action(std::span<const float> action) {
  if (action.size() != action_.size())
    throw std::invalid_argument("external disturbance: action has " + std::to_string(action.size()) +
                                " entries, the bound task takes " + std::to_string(action_.size()) +
                                (action_.empty() ? " (not bound to an environment yet)" : ""));
  std::copy(action.begin(), action.end(), action_.begin());
}

void ExternalDisturbance::disturbance(const DisturbanceQuery& query, std::span<double> d) {
  for (std::size_t i = 0; i < action_.size(); ++i) {
    const float a = action_[i];
    d[i] = std::isfinite(a) ? std::clamp(static_cast<double>(a), -1.0, 1.0) * high_[i] : 0.0;
  }
  const std::size_t n = std::min(query.observation.size(), last_observation_.size());
  std::copy_n(query.observation.begin(), n, last_observation_.begin());
}

}  // namespace hjarl::sim
