#pragma once
// What every `hjarl experiment` shares: the record of where and when it ran (revision, time) and the training of
// one method, resumable: a finished run whose stamp names the same effective config, budget and seed is reused.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hjarl/sim/task_config.hpp"
#include "hjarl/worker/training.hpp"

namespace hjarl::app {

double seconds_since(std::chrono::steady_clock::time_point t0);
// "2026-12-12T15:04:05Z".
std::string utc_now();
// `git rev-parse HEAD` of the working directory's repository, "unknown" without git or outside a repository.
std::string git_revision();
// Whether the working tree has uncommitted changes to tracked files; null when git cannot tell.
nlohmann::json git_dirty();
// The file's JSON, null when it is missing or not JSON.
nlohmann::json read_json_file(const std::filesystem::path& p);
// Writes through a temporary file and a rename, so a reader never sees half a file.
void write_text(const std::filesystem::path& p, const std::string& text);
// "a,b,,c" -> {a, b, c}.
std::vector<std::string> split(const std::string& text);
// sha256 of the file's bytes; "" when it cannot be read.
std::string file_sha256(const std::filesystem::path& p);
// What a run or an evaluation of `task` reads besides its config: {name: "<problem_hash> <values_sha256>"} of every
// value function its disturbance and its start distribution load from `dir` ("missing" for an absent or unreadable
// sidecar). Re-solving a function to the same values keeps it; new numerics (or another file) change it.
nlohmann::json value_function_fingerprint(const sim::TaskConfig& task, const std::filesystem::path& dir);
// hjarl -> HJARL, ppo -> PPO, rarl -> RARL, rap -> RAP; others unchanged.
std::string method_label(const std::string& method);

// The head of every experiment.json: {"experiment", "command", "git_revision", "git_dirty", "started", "steps",
// "seed", "value_functions", "configs"}.
nlohmann::json experiment_record(const std::string& experiment, const std::string& command, std::int64_t steps,
                                 std::uint64_t seed, const std::string& value_functions, const std::string& configs);

// The stamp a finished run leaves in its folder.
inline constexpr const char* kStampFile = "experiment_run.json";

struct MethodRun {
  std::string experiment;           // for messages: "quadrotor"
  std::string method;               // hjarl | ppo | rarl | rap
  std::filesystem::path config;     // configs/train/<task>_<method>.yaml
  std::filesystem::path run_dir;    // run.output_dir
  std::string expected_task;        // the config's task.name must be this
  std::int64_t steps = 0;
  std::uint64_t seed = 1;
  std::string value_functions;      // run.value_function_dir
  int workers = 0;                  // 0: the config's
};

struct TrainedMethod {
  // {"name", "label", "available", "reason" (when not), "config", "config_sha256", "value_functions" (fingerprint),
  //  "algorithm", "run_dir", "reused", "train_seconds", "training_evaluation" (when the run evaluated itself)}
  nlohmann::json record;
  std::optional<worker::TrainConfig> config;  // when available
  bool stopped = false;                       // `stop` was set while training (rerun to start it again)
};

// Reads the config with the run's overrides, then reuses the finished run (same effective config, steps, seed and
// value_function_fingerprint) or trains it (progress on stderr). A config that is missing or cannot be used makes
// the method "not available" with the reason, not an error.
TrainedMethod train_or_reuse(const MethodRun& run, const std::atomic<bool>* stop);

}  // namespace hjarl::app
