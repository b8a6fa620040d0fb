#pragma once
// Critic maps of the SIG game (the paper's heat-map figure, REFERENCE.md 5): a critic V_theta(s) over attacker
// positions with the defender fixed, beside the HJ truth, and how well the critic separates the HJ labels.
//
// Orientation: the defender's critic learns the defender's return (+200 on capture, -200 on arrival), so a good
// critic is HIGH where the defender wins (V_1v1 >= 0) and low inside the reach-avoid set (V_1v1 < 0, attacker
// wins), which is the paper's "low critic values inside the zero level". The score is therefore
//   AUC = P(critic at an HJ defender-win start > critic at an HJ attacker-win start) (+ ties / 2):
// 1 for a critic that orders states as V_1v1 does (e.g. the critic V_1v1 itself), 0 for -V_1v1, 0.5 for a constant.
#include <array>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hjarl/eval/capture_map.hpp"

namespace hjarl::eval {

// The critic of an observation of the SIG game (sim::sig_observation of env: (xA, yA, xD, yD), then the relative
// geometry with observation: relative).
using CriticFunction = std::function<double(std::span<const float> observation)>;

struct CriticMapConfig {
  std::array<double, 2> defender{0.5, 0.0};
  sim::ReachAvoidSigConfig env;  // the game whose observation the critic reads (relative_observation, destinations)
  Lattice lattice;  // where the critic is evaluated and the AUC computed (the capture map's starts)
  std::string critic_name = "critic";
};

struct CriticMapResult {
  CriticMapConfig config;
  std::string value_function_name;
  std::vector<double> critic;          // row-major over the lattice (j * points + i)
  std::vector<double> hj_value;        // V_1v1 at the same states
  std::vector<bool> hj_defender_wins;  // hj_value >= 0
  double auc = 0;                      // see above; NaN when either HJ class is empty
  hj::Slice critic_slice;              // the critic on the lattice
  hj::Slice value_slice;               // V_1v1 on the value grid's nodes (for the zero level)
};

CriticMapResult critic_map(const CriticFunction& critic, hj::ValueFunctionSource& vf_1v1, const CriticMapConfig& config);

// AUC, class sizes, critic range, per-start values ("per_start": [[xA, yA, critic, V], ...]).
nlohmann::json to_json(const CriticMapResult& result);

// The critic as a heat map (blue low, red high, white at 0) with the HJ zero level (black) drawn over it, the
// destination, axes, colour bar and title (hj::plot_heatmap).
void write_critic_map_png(const CriticMapResult& result, const std::filesystem::path& png,
                          const std::vector<hj::Rectangle>& destinations = {{0.6, 0.8, 0.1, 0.3}});

}  // namespace hjarl::eval
