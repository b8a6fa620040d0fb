#include "hjarl/hj/reachability_problem.hpp"

#include <stdexcept>

namespace hjarl::hj {

std::string to_string(ProblemMode m) {
  switch (m) {
    case ProblemMode::brs: return "brs";
    case ProblemMode::brt: return "brt";
    case ProblemMode::reach_avoid: return "reach_avoid";
    case ProblemMode::max_over_time: return "max_over_time";
  }
  return "?";
}

ProblemMode problem_mode_from_string(std::string_view s) {
  for (auto m : {ProblemMode::brs, ProblemMode::brt, ProblemMode::reach_avoid, ProblemMode::max_over_time})
    if (to_string(m) == s) return m;
  throw std::invalid_argument("unknown problem mode \"" + std::string(s) +
                              "\" (expected brs, brt, reach_avoid or max_over_time)");
}

}  // namespace hjarl::hj
