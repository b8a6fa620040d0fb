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

// The whole file ("" when it cannot be read).
std::string read_text(const std::filesystem::path& p);
// build/bin/<name> of the build the tests belong to.
std::filesystem::path binary(const std::string& name);
// Runs a shell command line; returns its exit status (-1 when it did not exit), its stdout into *out (else
// discarded).
int run_command(const std::string& command, std::string* out = nullptr);

}  // namespace hjarl::eval::test
