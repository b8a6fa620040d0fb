#include "hjarl/sim/hj_disturbance.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "hjarl/hj/solve_config.hpp"

namespace hjarl::sim {

std::vector<double> boltzmann_probabilities(const std::vector<double>& energies, double temperature) {
  if (!(temperature > 0) || !std::isfinite(temperature))
    throw std::invalid_argument("hj_boltzmann: temperature must be a finite number > 0, got " + std::to_string(temperature));
  if (energies.empty()) throw std::invalid_argument("hj_boltzmann: no levels");
  for (const double e : energies)
    if (!std::isfinite(e)) throw std::invalid_argument("hj_boltzmann: energies must be finite");
  const double e_min = *std::min_element(energies.begin(), energies.end());
  std::vector<double> p(energies.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) sum += p[i] = std::exp(-(energies[i] - e_min) / temperature);
  for (double& x : p) x /= sum;
  return p;
}

HjDisturbance::HjDisturbance(std::string name, std::vector<HjLevel> levels, std::vector<double> probabilities)
    : name_(std::move(name)), levels_(std::move(levels)), probabilities_(std::move(probabilities)) {
  if (levels_.empty()) throw std::invalid_argument(name_ + ": no value functions given");
  if (probabilities_.size() != levels_.size())
    throw std::invalid_argument(name_ + ": " + std::to_string(probabilities_.size()) + " probabilities for " +
                                std::to_string(levels_.size()) + " levels");
  double sum = 0.0;
  for (std::size_t i = 0; i < levels_.size(); ++i) {
    if (!levels_[i].source) throw std::invalid_argument(name_ + ": level " + std::to_string(i) + " has no value function");
    if (!std::isfinite(levels_[i].level) || levels_[i].level < 0)
      throw std::invalid_argument(name_ + ": level " + std::to_string(levels_[i].level) + " is not a finite level >= 0");
    if (!(probabilities_[i] >= 0)) throw std::invalid_argument(name_ + ": probabilities must be >= 0");
    sum += probabilities_[i];
  }
  if (std::fabs(sum - 1.0) > 1e-9)
    throw std::invalid_argument(name_ + ": probabilities sum to " + std::to_string(sum) + ", not 1");
  for (double& p : probabilities_) p /= sum;
  options_.worst_disturbance = true;
}

void HjDisturbance::bind(const DisturbanceSpec& spec) {
  const int n = spec.state.dim();
  for (const auto& l : levels_) {
    const auto& info = l.source->info();
    if (l.source->state_dim() != n)
      throw std::invalid_argument(name_ + ": value function " + info.name + " has " + std::to_string(l.source->state_dim()) +
                                  " state dimensions, " + spec.task + "'s adversary state has " + std::to_string(n));
    const int dd = hj::system_of(info)->disturbance_dim();
    if (dd != spec.disturbance.dim())
      throw std::invalid_argument(name_ + ": value function " + info.name + " (system " + info.system + ") has " +
                                  std::to_string(dd) + " disturbance components, " + spec.task + " takes " +
                                  std::to_string(spec.disturbance.dim()));
    disturbance_dim_ = dd;
  }
  state_.resize(n);
  clamped_.assign(n, 0);
  // Warm the result buffers to the one-state batch, so the first step allocates nothing either.
  result_.values.reserve(1);
  result_.gradients.reserve(n);
  result_.in_bounds.reserve(1);
  result_.optimal_controls.reserve(8);
  result_.worst_disturbances.reserve(disturbance_dim_);
}

void HjDisturbance::reset(RandomStream& rng) {
  const double u = rng.uniform();
  double cumulative = 0.0;
  current_ = static_cast<int>(levels_.size()) - 1;  // u in the rounding gap above the last sum
  for (std::size_t i = 0; i < probabilities_.size(); ++i) {
    cumulative += probabilities_[i];
    if (u < cumulative) {
      current_ = static_cast<int>(i);
      break;
    }
  }
  options_ = query_options(current_);
}

hj::ValueQueryOptions HjDisturbance::query_options(int index) const {
  hj::ValueQueryOptions o;
  o.worst_disturbance = true;
  const HjLevel& l = levels_.at(index);
  const auto& own = l.source->info().level;
  if (own && *own != l.level) o.level = l.level;
  return o;
}

void HjDisturbance::clamped_state(std::span<const double> state, std::span<double> clamped) const {
  const hj::Grid& grid = levels_[current_].source->grid();
  for (int i = 0; i < grid.ndim(); ++i)
    clamped[i] = grid.periodic(i) ? state[i] : std::clamp(state[i], grid.lo(i), grid.hi(i));
}

void HjDisturbance::disturbance(const DisturbanceQuery& query, std::span<double> d) {
  hj::ValueFunctionSource& source = *levels_[current_].source;
  const hj::Grid& grid = source.grid();
  for (int i = 0; i < grid.ndim(); ++i) {
    double x = query.state[i];
    if (!grid.periodic(i) && (x < grid.lo(i) || x > grid.hi(i))) {
      x = std::clamp(x, grid.lo(i), grid.hi(i));
      ++clamped_[i];
    }
    state_[i] = x;
  }
  source.query(state_, options_, result_);
  for (int i = 0; i < disturbance_dim_; ++i) d[i] = result_.worst_disturbances[i];
}

}  // namespace hjarl::sim
