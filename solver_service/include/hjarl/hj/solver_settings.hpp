#pragma once
// How the level-set equation is discretised: one settings struct with named presets.
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "hjarl/hj/boundary_conditions.hpp"
#include "hjarl/hj/reachability_problem.hpp"
#include "hjarl/hj/tvd_runge_kutta.hpp"
#include "hjarl/hj/upwind_derivatives.hpp"

namespace hjarl::hj {

enum class Dissipation { global, local };
// automatic: constant for max_over_time, extrapolate_away_from_zero for the set problems.
enum class BoundaryChoice { automatic, extrapolate_away_from_zero, constant };

struct SolverSettings {
  SpatialScheme spatial_scheme = SpatialScheme::eno2;
  TimeIntegrator time_integrator = TimeIntegrator::rk2;
  // global: alpha_i = max over the grid of the bound on |dH/dp_i|; local: the bound at each node.
  Dissipation dissipation = Dissipation::local;
  double cfl = 0.75;  // dt = cfl / max_x sum_i alpha_i(x) / dx_i
  BoundaryChoice boundary = BoundaryChoice::automatic;  // ghost values of non-periodic edges

  BoundaryCondition boundary_for(ProblemMode mode) const;

  // "low": upwind1 + rk1; "medium": eno2 + rk2; "high": weno5 + rk3; "very_high": weno5 + rk3, cfl 0.5.
  static SolverSettings with_accuracy(std::string_view preset);
};

std::string to_string(SpatialScheme);
std::string to_string(TimeIntegrator);
std::string to_string(Dissipation);
std::string to_string(BoundaryChoice);
BoundaryChoice boundary_choice_from_string(std::string_view);
// Parse the names above; throw std::invalid_argument listing the allowed names.
SpatialScheme spatial_scheme_from_string(std::string_view);
TimeIntegrator time_integrator_from_string(std::string_view);
Dissipation dissipation_from_string(std::string_view);

nlohmann::json to_json(const SolverSettings&);

}  // namespace hjarl::hj
