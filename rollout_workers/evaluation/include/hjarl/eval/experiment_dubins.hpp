#pragma once
// The pieces of `hjarl experiment reach-avoid-dubins` that do not train: the 7-game protocol of REFERENCE.md 2
// (the start states of configs/bridge/seven_games.csv), the HJ check that every start lies outside the attacker's
// reach-avoid set (the 6D dubins_1v1 reach-avoid value on a coarse grid: V_1v1 > 0 means the defender can win),
// the games played in-process in the simulator (hjarl_sim's ReachAvoidDubins against DubinsHjAttacker, exactly the
// training's environment) or read back from hjarl-bridge's games log (the same game through the bridge and
// simulated TurtleBot3s over DDS), the trajectory figure and REPORT.md, rendered from experiment.json alone so the
// report can be rebuilt (and tested) without training or robots.
//
// experiment.json:
//   {"experiment": "reach-avoid-dubins", "command", "git_revision", "git_dirty", "started", "wall_seconds", "steps",
//    "seed", "robots": "inprocess" | "sim", "starts_file", "starts": [[xA, yA, thA, xD, yD, thD] ...],
//    "value_functions", "value_function_1v0",
//    "hj_check": {"value_function", "points", "horizon", "solve_seconds", "reused", "values": [V_1v1 per start],
//                 "outside": [bool per start], "all_outside": bool},
//    "methods": [{"name": "hj_defender" | "pursuit" | "hjarl" | ..., "label", "reference": bool, "available": bool,
//                 "reason", "config", "config_sha256", "run_dir", "reused", "train_seconds",
//                 "training_evaluation": {...},
//                 "inprocess": {"captures", "games": [{"game", "outcome", "length", "duration", "initial_state"}],
//                               "file": "games/<name>_inprocess.jsonl"},
//                 "sim": {"captures", "games": [...], "file", "reused", "seconds", "exit_codes"} (robots sim)}],
//    "figures": {"trajectories_inprocess", "trajectories_sim"}}
// Paths inside it are relative to the experiment's folder.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "hjarl/eval/policy.hpp"
#include "hjarl/hj/solve_config.hpp"
#include "hjarl/hj/value_function_source.hpp"
#include "hjarl/sim/disturbance_source.hpp"
#include "hjarl/sim/reach_avoid_dubins.hpp"

namespace hjarl::eval {

using DubinsState = std::array<double, 6>;  // (xA, yA, thA, xD, yD, thD), game frame

struct ProtocolStart {
  int game = 0;
  DubinsState state{};
};

// Rows "game,xA,yA,thA,xD,yD,thD" ('#' comments and blank lines skipped), the format hjarl-bridge --starts and
// robot_bridge/scripts/seven_games.sh read. Throws std::runtime_error naming file:line.
std::vector<ProtocolStart> read_protocol_starts(const std::filesystem::path& csv);

// The authors' real-world captures out of 7 (REFERENCE.md 2): against the HJ attacker and a manually driven one.
struct PaperDubinsRow {
  const char* method;
  const char* label;
  int hj_attacker;
  int manual_attacker;
};
inline constexpr std::array<PaperDubinsRow, 3> kPaperDubinsCaptures{
    {{"hjarl", "HJARL", 6, 4}, {"rarl", "RARL", 4, 2}, {"rap", "RAP", 5, 3}}};

// The 6D 1v1 reach-avoid value of `game` (system dubins_1v1: attacker turn = control, minimises; defender turn =
// disturbance, maximises; target: attacker in a destination and not captured; avoid: captured) on points^6 nodes
// over the arena x [-pi, pi)^2, horizon = the game's time limit, named `name`. V < 0: the attacker reaches the
// destination uncaught whatever the defender does. 28^6 needs ~23 GB (REFERENCE.md 2); 16^6 about 0.5 GB.
hj::ValueFunctionSpec dubins_1v1_spec(const sim::ReachAvoidDubinsConfig& game, int points,
                                      const std::string& name = "dubins_1v1");

// V at each start (interpolated; starts outside the grid are clamped onto it by the interpolator).
std::vector<double> values_at(hj::ValueFunctionSource& vf, const std::vector<ProtocolStart>& starts);

// Turns the defender towards the attacker: a = clip(gain x wrap(bearing - thD), -1, 1) (turn = a x max turn), the
// bridge's rehearsal defender (PursuitDefender) in action units.
class DubinsPursuitDefender final : public Defender {
 public:
  explicit DubinsPursuitDefender(double gain = 5.0) : gain_(gain) {}
  const std::string& name() const override { return name_; }
  void act(std::span<const float> observation, std::span<const double> state, std::span<float> action) override;

 private:
  std::string name_ = "pursuit";
  double gain_;
};

// The optimal HJ defender on the 1v1 value: the defender maximises V, and its turn enters H as p_thD x u, so
// a = +1 when dV/dthD > 0, -1 when < 0 (bang-bang, the analogue of the HJ attacker's rule); where
// |dV/dthD| < flat_gradient (the saturated plateaus) pure pursuit instead; both counted.
class DubinsHjDefender final : public Defender {
 public:
  explicit DubinsHjDefender(hj::ValueFunctionSource& vf_1v1, double flat_gradient = 1e-3);
  const std::string& name() const override { return name_; }
  void act(std::span<const float> observation, std::span<const double> state, std::span<float> action) override;
  std::int64_t gradient_steps() const { return gradient_steps_; }
  std::int64_t pursuit_steps() const { return pursuit_steps_; }

 private:
  std::string name_ = "hj_defender";
  hj::ValueFunctionSource& vf_;
  double flat_gradient_;
  hj::ValueQueryResult result_;
  DubinsPursuitDefender pursuit_;
  std::int64_t gradient_steps_ = 0, pursuit_steps_ = 0;
};

struct PlayedGame {
  int game = 0;
  DubinsState initial_state{};
  std::string outcome;  // captured | attacker_arrived | time_limit | aborted
  int length = 0;       // control steps (ticks)
  double duration = 0;  // s
  std::vector<DubinsState> states;  // the initial state, then the state after every step (tick)
};

// One game from `start`: a ReachAvoidDubins of `game` set to the start state, the attacker (bound here) turning the
// attacker, the deterministic defender turning the defender, until capture, arrival or the time limit.
PlayedGame play_dubins_game(const sim::ReachAvoidDubinsConfig& game, Defender& defender,
                            sim::DisturbanceSource& attacker, const ProtocolStart& start);

// One line of hjarl-bridge's games log (robot_bridge/README.md, "Games log").
PlayedGame game_from_bridge_record(const nlohmann::json& record);
nlohmann::json to_json(const PlayedGame& g, bool with_states = true);
PlayedGame played_game_from_json(const nlohmann::json& j);

// The trajectories of the protocol games in the arena: destination (green), for every game the attacker's path
// (red) and the defender's (blue) from their start marks (circle: attacker, square: defender) to the end, where a
// capture is drawn as the capture-radius circle around the defender and an arrival as a filled red dot; game
// numbers at the starts; the outcome count in the title.
cv::Mat draw_dubins_games(const std::string& title, const sim::ReachAvoidDubinsConfig& game,
                          const std::vector<PlayedGame>& games, int plot_size = 600);
// Writes a figure as PNG (parent directories created); throws std::runtime_error naming the path.
void write_png(const cv::Mat& image, const std::filesystem::path& png);

// Captures out of the games.
int count_captures(const std::vector<PlayedGame>& games);

// REPORT.md from experiment.json (the table of captures per method beside the authors' 6/7, 4/7, 5/7, the games one
// by one with the HJ check of their starts, the figures, the record: config, seeds, revision, timings).
std::string render_dubins_report(const nlohmann::json& experiment);

}  // namespace hjarl::eval
