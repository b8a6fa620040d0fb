#pragma once
#include <CLI/CLI.hpp>

namespace hjarl::solver_app {

void add_solve_command(CLI::App& app);
void add_query_command(CLI::App& app);
void add_plot_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_bench_command(CLI::App& app);
// The exit code of the command that ran (0 on success, 1 on an error already reported).
int exit_code();

}  // namespace hjarl::solver_app
