#include "hjarl/sim/environment.hpp"

namespace hjarl::sim {

std::string_view outcome_name(Outcome o) {
  switch (o) {
    case Outcome::running: return "running";
    case Outcome::time_limit: return "time_limit";
    case Outcome::attacker_arrived: return "attacker_arrived";
    case Outcome::captured: return "captured";
    case Outcome::crashed: return "crashed";
  }
  return "?";
}

}  // namespace hjarl::sim
