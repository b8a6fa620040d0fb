#pragma once
// The pieces of `hjarl experiment reach-avoid-sig` that do not train: evaluating one defender at a defender
// position (capture map and critic map, the same files `hjarl eval` writes), the grid figures (one row per method,
// one column per defender position, tiled from the per-map PNGs) and REPORT.md, rendered from experiment.json
// alone so the report can be rebuilt (and tested) without training.
//
// experiment.json (the record the report is rendered from):
//   {"experiment": "reach-avoid-sig", "git_revision", "git_dirty", "started", "wall_seconds", "steps", "seed",
//    "lattice_points", "value_functions", "command",
//    "defender_positions": [[0.5, 0], [0, 0], [-0.5, -0.5]],
//    "methods": [{"name": "hj_defender" | "hjarl" | ..., "label", "reference": bool, "available": bool,
//                 "reason" (when not available), "config", "config_sha256", "run_dir", "reused",
//                 "train_seconds", "eval_seconds",
//                 "positions": [{"defender", "capture_fraction", "hj_defender_win_fraction", "recall",
//                                "precision", "timeouts", "captured", "arrived", "auc" (learned critics),
//                                "capture_png", "critic_png", "capture_json", "critic_json"}]}],
//    "figures": {"capture_grid", "critic_grid"}, "acceptance": {...}}
// Paths inside it are relative to the experiment's folder.
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "hjarl/eval/critic_map.hpp"
#include "hjarl/eval/policy.hpp"
#include "hjarl/sim/reach_avoid_sig.hpp"
#include "hjarl/sim/task_config.hpp"

namespace hjarl::eval {

// The paper's defender positions (REFERENCE.md 5), in the order of its table.
inline constexpr std::array<std::array<double, 2>, 3> kPaperDefenderPositions{{{0.5, 0.0}, {0.0, 0.0}, {-0.5, -0.5}}};

// The authors' capture fractions at those positions (REFERENCE.md 5).
struct PaperRow {
  const char* method;  // hjarl | rap | rarl
  const char* label;
  std::array<double, 3> capture;
};
inline constexpr std::array<PaperRow, 3> kPaperCaptureFractions{{{"hjarl", "HJARL", {0.959, 0.832, 0.615}},
                                                                 {"rap", "RAP", {0.958, 0.828, 0.611}},
                                                                 {"rarl", "RARL", {0.919, 0.598, 0.405}}}};

// The acceptance goals of issue 6 on the SIG game, for HJARL at every position.
inline constexpr double kAcceptanceRecall = 0.98;  // captured fraction of the HJ defender-win starts
inline constexpr double kAcceptanceAuc = 0.95;     // critic ROC AUC against the HJ labels

// "0.5_0", "0_0", "-0.5_-0.5": the position's tag in file names (as scripts/demo.sh).
std::string position_tag(std::array<double, 2> defender);
// "(0.5, 0)".
std::string position_label(std::array<double, 2> defender);

struct SigEvaluationSetup {
  sim::ValueFunctionResolver resolver;  // e.g. directory_resolver(results/value_functions)
  std::string vf_1v1 = "sig_1v1", vf_1v0 = "sig_1v0";
  sim::ReachAvoidSigConfig env;         // the game
  int lattice_points = 39;              // over [-0.95, 0.95]
};

// Plays the capture map of `defender` against the HJ attacker at `position` and, when `critic` is given, maps the
// critic; writes <capture_prefix>.{png,json} and <critic_prefix>.{png,json} (the files of `hjarl eval`) and returns
// the cell's numbers (the "positions" entry above, PNG/JSON paths relative to `relative_to`).
nlohmann::json evaluate_sig_position(Defender& defender, const CriticFunction* critic, const std::string& critic_name,
                                     const SigEvaluationSetup& setup, std::array<double, 2> position,
                                     const std::filesystem::path& capture_prefix,
                                     const std::filesystem::path& critic_prefix,
                                     const std::filesystem::path& relative_to);

// A grid figure: a title band, a header band of column labels, a band of row labels on the left, and one tile per
// cell, each tile the cell's PNG resized to tile_width x tile_height (a grey "not available" tile when the path is
// empty or cannot be read).
struct GridLayout {
  int tile_width = 304, tile_height = 344;  // 0.4 of the per-map figures (760 x 860)
  int label_width = 180, header_height = 40, title_height = 44, gap = 6;
  int width(int columns) const { return label_width + columns * (tile_width + gap) + gap; }
  int height(int rows) const { return title_height + header_height + rows * (tile_height + gap) + gap; }
  // Top-left pixel (x, y) of the tile of (row, column).
  std::array<int, 2> tile_origin(int row, int column) const {
    return {label_width + gap + column * (tile_width + gap), title_height + header_height + row * (tile_height + gap)};
  }
};

cv::Mat compose_grid(const std::string& title, const std::vector<std::string>& row_labels,
                     const std::vector<std::string>& column_labels,
                     const std::vector<std::vector<std::filesystem::path>>& cells, const GridLayout& layout = {});
// compose_grid written as PNG (parent directories created); throws std::runtime_error naming the path.
void write_grid_png(const cv::Mat& grid, const std::filesystem::path& png);

// The acceptance check from experiment.json: per position HJARL's recall and AUC against the goals
// ({"goal": ..., "hjarl_available", "recall": [...], "auc": [...], "recall_ok", "auc_ok", "passed"}).
nlohmann::json sig_acceptance(const nlohmann::json& experiment);

// REPORT.md from experiment.json (figures, the table beside the authors' numbers, acceptance, methods not
// available, the record: config, seeds, revision, timings).
std::string render_sig_report(const nlohmann::json& experiment);

}  // namespace hjarl::eval
