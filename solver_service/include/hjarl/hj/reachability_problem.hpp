#pragma once
// What is being solved: the terminal cost l, the optional avoid function g, the problem mode and
// the time settings. With V(x, tau) the value at time-to-go tau, every mode integrates
//   V_tau = H(x, grad V)       with H = opt_u opt_d grad V . f   (hamiltonian.hpp)
// from V(x, 0) = l(x), and differs only in what is applied after each Runge-Kutta stage:
//   brs            nothing                          (states that reach {l <= 0} at exactly tau)
//   brt            V_tau = min(0, H)                (a tube: the set {V <= 0} only grows)
//   reach_avoid    V <- max(min(V, l), g)           (the paper's max{min{V_t + H, l - V}, g - V} = 0)
//   max_over_time  V <- max(V, l)                   (V = opt_u opt_d max_{s <= tau} l(x(s)))
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace hjarl::hj {

enum class ProblemMode { brs, brt, reach_avoid, max_over_time };

std::string to_string(ProblemMode);
ProblemMode problem_mode_from_string(std::string_view);  // throws std::invalid_argument

struct ReachabilityProblem {
  ProblemMode mode = ProblemMode::brt;
  std::vector<float> target;  // l at every node (negative inside the target)
  std::vector<float> avoid;   // g at every node (positive inside the avoid set); reach_avoid only, may be empty
};

struct TimeSettings {
  double horizon = 1.0;              // seconds of backward time (the maximum when converging)
  double save_interval = 0.0;        // > 0: keep a slice at every multiple of it (and at tau = 0)
  bool keep_slices = false;          // store the slices in the result
  double convergence_tolerance = 0;  // > 0: stop once max |V(t_k) - V(t_{k-1})| over a save interval < it
  double max_step = 0;               // > 0: upper bound on the time step (the CFL step otherwise)
};

}  // namespace hjarl::hj
