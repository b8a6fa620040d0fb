#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "hjarl/dds/participant.hpp"

namespace hjarl::solver_app {

void add_solve_command(CLI::App& app);
void add_query_command(CLI::App& app);
void add_plot_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_serve_command(CLI::App& app);
// The exit code of the command that ran (0 on success, 1 on an error already reported).
int exit_code();

// Runs a command body, turning every error into a one-line message and exit code 1.
void guarded(const std::function<void()>& body);
// "1,2.5,-3" -> numbers; throws std::invalid_argument naming `what` and the bad item.
std::vector<double> parse_numbers(const std::string& text, const std::string& what);

// The DDS flags of the commands that talk to the service.
struct DdsCliOptions {
  int domain = -1;  // -1: HJARL_DOMAIN_ID or 0
  std::string transport = "automatic";
  std::string profiles;
  double timeout_seconds = 5.0;
};
void add_dds_options(CLI::App& cmd, DdsCliOptions& options);
std::unique_ptr<dds::Participant> make_participant(const DdsCliOptions& options, const std::string& name);

}  // namespace hjarl::solver_app
