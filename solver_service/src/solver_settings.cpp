#include "hjarl/hj/solver_settings.hpp"

#include <stdexcept>

namespace hjarl::hj {

SolverSettings SolverSettings::with_accuracy(std::string_view preset) {
  SolverSettings s;
  if (preset == "low") {
    s.spatial_scheme = SpatialScheme::upwind1;
    s.time_integrator = TimeIntegrator::rk1;
  } else if (preset == "medium") {
    s.spatial_scheme = SpatialScheme::eno2;
    s.time_integrator = TimeIntegrator::rk2;
  } else if (preset == "high") {
    s.spatial_scheme = SpatialScheme::weno5;
    s.time_integrator = TimeIntegrator::rk3;
  } else if (preset == "very_high") {
    s.spatial_scheme = SpatialScheme::weno5;
    s.time_integrator = TimeIntegrator::rk3;
    s.cfl = 0.5;
  } else {
    throw std::invalid_argument("unknown accuracy preset \"" + std::string(preset) +
                                "\" (expected low, medium, high or very_high)");
  }
  return s;
}

std::string to_string(SpatialScheme s) {
  switch (s) {
    case SpatialScheme::upwind1: return "upwind1";
    case SpatialScheme::eno2: return "eno2";
    case SpatialScheme::weno5: return "weno5";
  }
  return "?";
}
std::string to_string(TimeIntegrator t) {
  switch (t) {
    case TimeIntegrator::rk1: return "rk1";
    case TimeIntegrator::rk2: return "rk2";
    case TimeIntegrator::rk3: return "rk3";
  }
  return "?";
}
std::string to_string(Dissipation d) { return d == Dissipation::global ? "global" : "local"; }

SpatialScheme spatial_scheme_from_string(std::string_view s) {
  for (auto v : {SpatialScheme::upwind1, SpatialScheme::eno2, SpatialScheme::weno5})
    if (to_string(v) == s) return v;
  throw std::invalid_argument("unknown spatial scheme \"" + std::string(s) + "\" (expected upwind1, eno2 or weno5)");
}
TimeIntegrator time_integrator_from_string(std::string_view s) {
  for (auto v : {TimeIntegrator::rk1, TimeIntegrator::rk2, TimeIntegrator::rk3})
    if (to_string(v) == s) return v;
  throw std::invalid_argument("unknown time integrator \"" + std::string(s) + "\" (expected rk1, rk2 or rk3)");
}
Dissipation dissipation_from_string(std::string_view s) {
  for (auto v : {Dissipation::global, Dissipation::local})
    if (to_string(v) == s) return v;
  throw std::invalid_argument("unknown dissipation \"" + std::string(s) + "\" (expected global or local)");
}

BoundaryCondition SolverSettings::boundary_for(ProblemMode mode) const {
  switch (boundary) {
    case BoundaryChoice::constant: return BoundaryCondition::constant;
    case BoundaryChoice::extrapolate_away_from_zero: return BoundaryCondition::extrapolate_away_from_zero;
    case BoundaryChoice::automatic: break;
  }
  return mode == ProblemMode::max_over_time ? BoundaryCondition::constant
                                            : BoundaryCondition::extrapolate_away_from_zero;
}

std::string to_string(BoundaryChoice b) {
  switch (b) {
    case BoundaryChoice::automatic: return "automatic";
    case BoundaryChoice::extrapolate_away_from_zero: return "extrapolate_away_from_zero";
    case BoundaryChoice::constant: return "constant";
  }
  return "?";
}
BoundaryChoice boundary_choice_from_string(std::string_view s) {
  for (auto v : {BoundaryChoice::automatic, BoundaryChoice::extrapolate_away_from_zero, BoundaryChoice::constant})
    if (to_string(v) == s) return v;
  throw std::invalid_argument("unknown boundary \"" + std::string(s) +
                              "\" (expected automatic, extrapolate_away_from_zero or constant)");
}

nlohmann::json to_json(const SolverSettings& s) {
  return {{"spatial_scheme", to_string(s.spatial_scheme)},
          {"time_integrator", to_string(s.time_integrator)},
          {"dissipation", to_string(s.dissipation)},
          {"cfl", s.cfl},
          {"boundary", to_string(s.boundary)}};
}

}  // namespace hjarl::hj
