#pragma once
// Coarse SIG value functions solved in-process once per test run (the shipped 45^4 files are not needed), and
// small helpers of the evaluator's tests.
#include <filesystem>
#include <string>

#include "hjarl/hj/value_function.hpp"

namespace hjarl::eval::test {

// sig_1v1 on 21^4 nodes over [-1, 1]^4 (horizon 2.5 s) and sig_1v0 on 41^2 (horizon 2 s): the shipped problems
// on coarser grids.
const hj::ValueFunction& sig_1v1();
const hj::ValueFunction& sig_1v0();

// A fresh, empty folder under the system's temporary directory.
std::filesystem::path fresh_dir(const std::string& name);

}  // namespace hjarl::eval::test
