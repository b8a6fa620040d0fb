#pragma once
// Solves the first value function of a solve config given as YAML text (coarse grids for tests).
#include <string>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/solve_config.hpp"

namespace hjarl::testing {

inline hj::ValueFunction solve_from_yaml(const std::string& yaml, const std::string& source = "test.yaml") {
  auto doc = config::load_string(yaml, source);
  const auto cfg = hj::read_solve_config(doc);
  return hj::solve_value_function(cfg.value_functions.at(0));
}

}  // namespace hjarl::testing
