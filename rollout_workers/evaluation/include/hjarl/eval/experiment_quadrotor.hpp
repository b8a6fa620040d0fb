#pragma once
// The pieces of `hjarl experiment quadrotor` that do not train: the paper's episode-length table (REFERENCE.md 3),
// learning curves read from the runs' stats.jsonl and drawn as a PNG, the acceptance check and REPORT.md, all
// rendered from experiment.json alone so the report can be rebuilt (and tested) without training.
//
// experiment.json:
//   {"experiment": "quadrotor", "git_revision", "git_dirty", "started", "wall_seconds", "steps", "seed", "command",
//    "value_functions", "episodes", "eval_seeds", "first_eval_seed",
//    "disturbances": ["hj_random_level", "random", "constant"],
//    "methods": [{"name", "label", "available", "reason" (when not), "config", "config_sha256", "run_dir", "reused",
//                 "train_seconds", "eval_seconds",
//                 "results": {"<disturbance>": {"length_mean", "length_std", "episodes", "length_per_seed": [...],
//                                               "return_mean", "outcomes": {...}, "file"}}}],
//    "figures": {"learning_curves"}, "acceptance": {...}}
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

namespace hjarl::eval {

// The evaluation disturbances of the paper's table, in its column order, with their column labels.
inline constexpr std::array<const char*, 3> kQuadrotorDisturbances{"hj_random_level", "random", "constant"};
inline constexpr std::array<const char*, 3> kQuadrotorDisturbanceLabels{"random HJ", "random", "constant"};

struct PaperLength {
  double mean, std;
};
struct QuadrotorPaperRow {
  const char* method;
  const char* label;
  std::array<PaperLength, 3> length;  // columns of kQuadrotorDisturbances
};
// REFERENCE.md 3: mean +- std episode length (max 1000) of the authors' policies.
inline constexpr std::array<QuadrotorPaperRow, 4> kPaperQuadrotorLengths{{
    {"hjarl", "HJARL", {{{702, 454}, {901, 295}, {677, 457}}}},
    {"ppo", "PPO", {{{287, 430}, {968, 171}, {638, 474}}}},
    {"rarl", "RARL", {{{253, 408}, {738, 433}, {313, 449}}}},
    {"rap", "RAP", {{{257, 411}, {802, 394}, {675, 458}}}},
}};

// Issue 6's goal on the quadrotor: HJARL's mean episode length under each disturbance, and HJARL >= RARL and RAP.
inline constexpr double kAcceptanceMeanLength = 900.0;

struct LearningCurve {
  std::string label;
  std::vector<double> steps, episode_length, episode_return;  // one entry per update that finished episodes
};

// A run's learning curve from its stats.jsonl (one JSON object per update with total_steps, episode_length_mean,
// episode_return_mean and episodes); updates that finished no episode are skipped. Throws std::runtime_error
// naming the file (and the line) when it cannot be read or a line is not such an object.
LearningCurve read_learning_curve(const std::filesystem::path& stats_jsonl, const std::string& label);

// Two panels side by side, mean episode length and mean episode return of the training episodes against
// environment steps, one coloured line per curve (colours in curve order, see learning_curve_colour), a legend.
cv::Mat plot_learning_curves(const std::vector<LearningCurve>& curves, const std::string& title);
// plot_learning_curves written as PNG (parent directories created); throws std::runtime_error naming the path.
void write_learning_curves_png(const std::vector<LearningCurve>& curves, const std::string& title,
                               const std::filesystem::path& png);
// The BGR colour of the k-th curve.
cv::Scalar learning_curve_colour(std::size_t k);

// {"goal", "hjarl_available", "hjarl": [mean per column], "length_ok", "versus": {"rarl": [bool...], "rap": ...},
//  "versus_ok", "passed"} from experiment.json.
nlohmann::json quadrotor_acceptance(const nlohmann::json& experiment);

// REPORT.md from experiment.json: this project's table beside the paper's, acceptance, figures, the record.
std::string render_quadrotor_report(const nlohmann::json& experiment);

}  // namespace hjarl::eval
