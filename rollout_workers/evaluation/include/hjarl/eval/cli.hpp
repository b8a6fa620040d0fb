#pragma once
// The evaluator's command line: capture-map, critic-map and episodes, added to any CLI11 app, so the same flags
// and code serve `hjarl eval ...` (the umbrella command) and `hjarl-eval ...` (its alias, kept for scripts).
// Progress on stderr, results as JSON on stdout (and in the --out files).
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

namespace hjarl::eval {

class EvalCommands {
 public:
  virtual ~EvalCommands() = default;
  // True when one of the subcommands was given on the command line.
  virtual bool parsed() const = 0;
  // Runs the parsed subcommand: 0 on success, 2 on a usage error, 1 on any other error (messages on stderr,
  // prefixed with `program`).
  virtual int run(const std::string& program) const = 0;
};

// Adds the subcommands capture-map, critic-map and episodes to `parent` (an app or a subcommand, e.g. `eval`);
// the returned object holds the flags' storage and must outlive parsing.
std::unique_ptr<EvalCommands> add_eval_commands(CLI::App& parent);

}  // namespace hjarl::eval
