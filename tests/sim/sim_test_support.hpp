#pragma once
// Shared fixtures of test_sim: small value functions solved in-process (coarse grids, a second or less each,
// solved once per test process), and the heap-allocation counter of allocation_counter.cpp.
#include <cstdint>
#include <memory>
#include <string>

#include "hjarl/hj/value_function.hpp"
#include "hjarl/hj/value_function_source.hpp"

namespace hjarl::sim::test {

// Number of operator new calls in this process so far (test_sim replaces the global operator new).
std::uint64_t allocation_count();

// Coarse solves of the shipped problems (same systems and parameters as configs/*.yaml):
//   sig_1v1 (25^4, horizon 2.5), sig_1v0 (41^2, horizon 2), dubins_1v0 (41x41x36, horizon 15),
//   quadrotor_6d at level 1.0 or any other (9^6, horizon 0.5; each level solved once, from one thread).
const hj::ValueFunction& sig_1v1();
const hj::ValueFunction& sig_1v0();
const hj::ValueFunction& dubins_1v0();
const hj::ValueFunction& quadrotor_level1();
const hj::ValueFunction& quadrotor_at_level(double level);

}  // namespace hjarl::sim::test
