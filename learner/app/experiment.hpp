#pragma once
// `hjarl experiment NAME`: train the methods, evaluate them, write the report (experiment.cpp).
#include <atomic>
#include <memory>

#include <CLI/CLI.hpp>

namespace hjarl::app {

class ExperimentCommands {
 public:
  virtual ~ExperimentCommands() = default;
  virtual bool parsed() const = 0;
  // stop: set by SIGINT/SIGTERM (training checkpoints and the experiment stops; rerunning resumes).
  virtual int run(const std::atomic<bool>* stop) const = 0;
};

// Adds `experiment` (with `reach-avoid-sig`) to the app.
std::unique_ptr<ExperimentCommands> add_experiment_commands(CLI::App& app);

}  // namespace hjarl::app
