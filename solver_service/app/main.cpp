// hjarl-solver: solve HJI value functions, query them, plot them, benchmark the solver.
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "solver_commands.hpp"

int main(int argc, char** argv) {
  // stdout carries only the JSON results (scripts parse it); progress, warnings and errors go to stderr.
  spdlog::set_default_logger(spdlog::stderr_color_mt("hjarl-solver"));
  CLI::App app{"hjarl-solver: Hamilton-Jacobi-Isaacs value functions for HJARL"};
  app.require_subcommand(1);
  hjarl::solver_app::add_solve_command(app);
  hjarl::solver_app::add_query_command(app);
  hjarl::solver_app::add_plot_command(app);
  hjarl::solver_app::add_info_command(app);
  hjarl::solver_app::add_bench_command(app);
  hjarl::solver_app::add_serve_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return hjarl::solver_app::exit_code();
}
