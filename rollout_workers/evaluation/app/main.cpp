// hjarl-eval: the alias of `hjarl eval` (same flags, same code: hjarl/eval/cli.hpp), kept so scripts keep working.
#include <CLI/CLI.hpp>

#include "hjarl/eval/cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"hjarl-eval: capture maps, critic maps and episode statistics of policies (alias of `hjarl eval`)"};
  app.require_subcommand(1);
  const auto commands = hjarl::eval::add_eval_commands(app);
  CLI11_PARSE(app, argc, argv);
  return commands->run("hjarl-eval");
}
