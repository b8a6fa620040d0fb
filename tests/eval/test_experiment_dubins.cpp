// `hjarl experiment reach-avoid-dubins`: the 7-game protocol's start states against the HJ reach-avoid set, games
// with hand-made players whose outcomes are worked out by hand, the bridge's games log read back, the report from
// a hand-made experiment.json, and a tiny end-to-end run through the binary (a few thousand training steps; the
// games in-process and through hjarl-bridge against hjarl-tb3-sim processes over DDS) and its reuse on a rerun.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/wait.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "eval_test_support.hpp"
#include "hjarl/common/config.hpp"
#include "hjarl/eval/experiment_dubins.hpp"
#include "hjarl/hj/solve_config.hpp"
#include "hjarl/hj/value_function_file.hpp"
#include "hjarl/sim/basic_disturbances.hpp"
#include "../support/test_domain.hpp"

using namespace hjarl;
using namespace hjarl::eval;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using test::binary;
using test::read_text;


constexpr double kPi = 3.14159265358979323846;

// A defender that never turns (action 0): with a non-turning attacker both cars drive straight lines.
class StraightDefender final : public Defender {
 public:
  const std::string& name() const override { return name_; }
  void act(std::span<const float>, std::span<const double>, std::span<float> action) override { action[0] = 0.0f; }

 private:
  std::string name_ = "straight";
};

}  // namespace

// The protocol's starts (configs/bridge/seven_games.csv) lie outside the attacker's reach-avoid set: the 6D 1v1
// value, solved here on 11^6 nodes (the experiment uses 16^6), is positive at each of them. The same value is
// negative where the attacker obviously wins (inside the destination's reach with the defender in the far corner),
// so the grid resolves the set at all.
TEST(DubinsProtocol, StartsAreOutsideTheHjReachAvoidSet) {
  const auto starts = read_protocol_starts(fs::path(HJARL_SOURCE_DIR) / "configs/bridge/seven_games.csv");
  ASSERT_EQ(starts.size(), 7u);
  for (std::size_t k = 0; k < starts.size(); ++k) EXPECT_EQ(starts[k].game, static_cast<int>(k + 1));
  const sim::ReachAvoidDubinsConfig game;  // the robots' game (REFERENCE.md 2)
  const auto spec = dubins_1v1_spec(game, 11);
  EXPECT_EQ(spec.grid.ndim(), 6);
  EXPECT_EQ(spec.mode, hj::ProblemMode::reach_avoid);
  hj::LocalValueFunction vf(hj::solve_value_function(spec));
  const auto v = values_at(vf, starts);
  ASSERT_EQ(v.size(), 7u);
  for (std::size_t k = 0; k < v.size(); ++k) EXPECT_GT(v[k], 0.05) << "game " << k + 1;
  // The attacker 0.05 m below the destination heading into it, or inside it; the defender far away.
  const std::vector<ProtocolStart> attacker_wins{{1, {0.7, 0.05, kPi / 2, -0.9, -0.9, 0.0}},
                                                 {2, {0.7, 0.2, 0.0, -0.9, 0.9, 0.0}}};
  for (const double w : values_at(vf, attacker_wins)) EXPECT_LT(w, 0.0);
}

TEST(DubinsProtocol, StartFileErrorsNameTheLine) {
  const fs::path dir = test::fresh_dir("dubins_starts");
  std::ofstream(dir / "bad.csv") << "# game,xA,yA,thA,xD,yD,thD\n1,0,0,0,0.5,0.5,0\n2,0,0,0,0.5\n";
  try {
    read_protocol_starts(dir / "bad.csv");
    FAIL() << "a short row was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_protocol_starts(dir / "missing.csv"), std::runtime_error);
}

// Straight lines, outcomes by hand (0.22 m/s, 20 Hz, capture 0.30 m, destination [0.6, 0.8] x [0.1, 0.3]):
//   1. head-on on y = 0.2, 1.5 m apart, closing at 0.44 m/s: 0.30 m after 1.2 / 0.44 = 2.73 s, step 55 (2.75 s);
//      the attacker is then at x = 0.105, short of the destination: captured
//   2. the attacker 0.6 m west of the destination heading east, the defender driving away: x = 0.6 after
//      2.73 s, step 55: arrived
//   3. both driving into opposite walls (clamped onto the arena), 2.9 m apart: the time limit after 300 steps
// One capture out of three.
TEST(DubinsProtocol, HandMadePlayersGiveTheCountWorkedOutByHand) {
  const sim::ReachAvoidDubinsConfig game;
  const std::vector<ProtocolStart> starts{{1, {-0.5, 0.2, 0.0, 1.0, 0.2, kPi}},
                                          {2, {0.0, 0.2, 0.0, -1.0, -1.0, -3 * kPi / 4}},
                                          {3, {-1.0, -1.0, kPi, 1.0, 1.0, 0.0}}};
  StraightDefender defender;
  sim::NoDisturbance attacker;
  std::vector<PlayedGame> games;
  for (const auto& s : starts) games.push_back(play_dubins_game(game, defender, attacker, s));
  ASSERT_EQ(games.size(), 3u);
  EXPECT_EQ(games[0].outcome, "captured");
  EXPECT_EQ(games[0].length, 55);
  EXPECT_EQ(games[1].outcome, "attacker_arrived");
  EXPECT_EQ(games[1].length, 55);
  EXPECT_EQ(games[2].outcome, "time_limit");
  EXPECT_EQ(games[2].length, 300);
  EXPECT_EQ(count_captures(games), 1);
  // States: the start, then one per step; the head-on game ends 0.30 m apart at most.
  ASSERT_EQ(games[0].states.size(), 56u);
  for (const int i : {0, 1, 3, 4}) EXPECT_EQ(games[0].states.front()[i], starts[0].state[i]);
  const auto& end = games[0].states.back();
  EXPECT_LE(std::hypot(end[0] - end[3], end[1] - end[4]), 0.30);
  EXPECT_NEAR(end[0], -0.5 + 0.22 * 2.75, 1e-9);
  EXPECT_DOUBLE_EQ(games[0].duration, 55 * 0.05);
  EXPECT_NEAR(games[2].states.back()[0], -1.1, 1e-12);  // clamped onto the arena's edge

  // Pursuit against the same straight attacker from the head-on start: also a capture, no later than straight.
  DubinsPursuitDefender pursuit;
  const auto p = play_dubins_game(game, pursuit, attacker, starts[0]);
  EXPECT_EQ(p.outcome, "captured");
  EXPECT_LE(p.length, 55);

  // The trajectory figure: the requested plot size plus the margins.
  const cv::Mat img = draw_dubins_games("hand-made", game, games, 400);
  EXPECT_EQ(img.cols, 100 + 400 + 20);
  EXPECT_EQ(img.rows, 60 + 400 + 70);
}

TEST(DubinsProtocol, BridgeLogRecordRoundTrip) {
  // A line as hjarl-bridge writes it (robot_bridge/README.md, "Games log"), trimmed to what is read.
  const json rec = {{"game", 1},
                    {"defender", "pursuit"},
                    {"attacker", "hj_attacker"},
                    {"initial_state", {-0.9, 0.2, 0.0, 0.5, -0.3, 1.57}},
                    {"outcome", "captured"},
                    {"stop_reason", "game_over"},
                    {"length", 2},
                    {"duration", 0.1},
                    {"states", {{-0.9, 0.2, 0.0, 0.5, -0.3, 1.57}, {-0.89, 0.2, 0.0, 0.5, -0.29, 1.6}}}};
  const PlayedGame g = game_from_bridge_record(rec);
  EXPECT_EQ(g.game, 1);
  EXPECT_EQ(g.outcome, "captured");
  EXPECT_EQ(g.length, 2);
  EXPECT_DOUBLE_EQ(g.duration, 0.1);
  ASSERT_EQ(g.states.size(), 2u);
  EXPECT_DOUBLE_EQ(g.states[1][4], -0.29);
  const PlayedGame back = played_game_from_json(to_json(g));
  EXPECT_EQ(back.states, g.states);
  EXPECT_EQ(back.initial_state, g.initial_state);
  EXPECT_FALSE(to_json(g, false).contains("states"));
}

TEST(DubinsReport, TableBesideThePaperFromHandMadeJson) {
  json e;
  e["experiment"] = "reach-avoid-dubins";
  e["steps"] = 4096;
  e["seed"] = 2;
  e["robots"] = "sim";
  e["random_starts"] = 10;
  e["starts_file"] = "configs/bridge/seven_games.csv";
  e["starts"] = json::array();
  for (int k = 0; k < 7; ++k) e["starts"].push_back({-0.9, 0.1 * k, 0.0, 0.5, 0.0, kPi});
  e["hj_check"] = {{"value_function", "value_functions/dubins_1v1_16"}, {"points", 16}, {"horizon", 15.0},
                   {"values", {0.18, 0.18, 0.17, 0.16, 0.16, 0.18, -0.01}}, {"all_outside", false},
                   {"random_starts_outside", 0.7}};
  const auto games = [](int captures) {
    json g = {{"captures", captures}, {"games", json::array()}};
    for (int k = 0; k < 7; ++k)
      g["games"].push_back({{"game", k + 1}, {"outcome", k < captures ? "captured" : "attacker_arrived"},
                            {"duration", 1.5}, {"length", 30}});
    return g;
  };
  e["methods"] = json::array();
  e["methods"].push_back({{"name", "pursuit"}, {"label", "pursuit (rehearsal)"}, {"reference", true}, {"available", true},
                          {"inprocess", games(7)}, {"sim", games(7)},
                          {"hj_random_starts", {{"captured", 0.5}, {"attacker_arrived", 0.5}}}});
  e["methods"].push_back({{"name", "hjarl"}, {"label", "HJARL"}, {"reference", false}, {"available", true},
                          {"config", "configs/train/dubins_hjarl.yaml"}, {"config_sha256", std::string(64, 'b')},
                          {"algorithm", "hjarl"}, {"train_seconds", 40.0}, {"inprocess", games(5)}, {"sim", games(4)},
                          {"hj_random_starts", {{"captured", 0.52}, {"attacker_arrived", 0.48}}}});
  e["methods"].push_back({{"name", "rarl"}, {"label", "RARL"}, {"reference", false}, {"available", false},
                          {"reason", "no config configs/train/dubins_rarl.yaml"}});
  e["figures"] = {{"trajectories", "trajectories.png"}};
  const std::string md = render_dubins_report(e);
  EXPECT_NE(md.find("| HJARL | 5/7 | 4/7 | 0.520 / 0.480 | 6/7 | 4/7 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| pursuit (rehearsal) (reference) | 7/7 | 7/7 | 0.500 / 0.500 | - | - |"), std::string::npos) << md;
  EXPECT_NE(md.find("| RARL | not available | not available | not available | 4/7 | 2/7 |"), std::string::npos) << md;
  EXPECT_NE(md.find("**Not every start is outside**"), std::string::npos);
  EXPECT_NE(md.find("| 7 | -0.90, 0.60, 0.00 | 0.50, 0.00, 3.14 | -0.010 |"), std::string::npos) << md;
  EXPECT_NE(md.find("![trajectories](trajectories.png)"), std::string::npos);
  EXPECT_NE(md.find("gives the defender 0.700"), std::string::npos);
}

// The experiment through the binary, tiny: HJARL for 4096 steps on a coarse dubins_1v0 (solved here), no 1v1 check,
// two protocol games with obvious outcomes for the pursuit defender (head-on, capture within ~2 s), played
// in-process and through hjarl-bridge / hjarl-tb3-sim on this process's own DDS domain. Then the same command again:
// training and the robots' games are reused.
TEST(ExperimentDubins, TinyRunInProcessAndOnSimulatedRobotsAndResumes) {
  for (const char* b : {"hjarl", "hjarl-bridge", "hjarl-tb3-sim"})
    if (!fs::exists(binary(b))) GTEST_SKIP() << "build " << b << " first";
  const fs::path dir = test::fresh_dir("tiny_dubins_experiment");
  const fs::path configs = dir / "configs", vfs = dir / "vf", out = dir / "out";
  fs::create_directories(configs);
  {
    auto doc = config::load_string(R"(
value_functions:
  - name: dubins_1v0
    system: dubins_1v0
    parameters: {speed: 0.22, attacker_max_turn: 1.0, destinations: [[0.6, 0.8, 0.1, 0.3]]}
    grid: {lo: [-1.1, -1.1, -3.141592653589793], hi: [1.1, 1.1, 3.141592653589793], points: [41, 41, 36],
           periodic: [false, false, true]}
    mode: brt
    time: {horizon: 2.0}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
)", "test_experiment_dubins");
    hj::save_value_function(hj::solve_value_function(hj::read_solve_config(doc).value_functions.at(0)), vfs);
  }
  std::ofstream(configs / "dubins_hjarl.yaml") << R"(run:
  name: dubins_hjarl
  seed: 1
  total_steps: 4096
  workers: 1
  output_dir: unused
  value_function_dir: unused
algorithm: hjarl
task:
  name: reach_avoid_dubins
  env: {speed: 0.22, attacker_max_turn: 1.0, defender_max_turn: 1.0, capture_radius: 0.30,
        destinations: [[0.6, 0.8, 0.1, 0.3]], dt: 0.05, max_steps: 300, arena_half_width: 1.1}
  disturbance: {kind: hj_attacker, value_function_1v0: dubins_1v0}
rollout: {num_envs: 2, num_steps: 1024}
policy: {actor_hidden: [16, 16], critic_hidden: [16, 16], activation: tanh}
ppo: {num_minibatches: 4, update_epochs: 1}
evaluation: {episodes: 2, seed: 5}
)";
  // Head-on starts: the attacker heading east for the destination, the defender facing it 0.8 m away.
  std::ofstream(dir / "starts.csv") << "# game,xA,yA,thA,xD,yD,thD\n1,-0.6,0.2,0.0,0.2,0.2,3.14159\n"
                                       "2,-0.6,-0.6,0.0,0.2,-0.6,3.14159\n";
  const std::string domain = std::to_string(hjarl::testing::exclusive_test_domain());
  const std::string command =
      binary("hjarl").string() + " experiment reach-avoid-dubins --steps 4096 --seed 2 --methods hjarl --robots sim" +
      " --check-points 0 --random-starts 10 --references pursuit --configs " + configs.string() +
      " --value-functions " + vfs.string() + " --starts " + (dir / "starts.csv").string() + " --out " + out.string() +
      " --bin-dir " + (fs::path(HJARL_BINARY_DIR) / "bin").string() + " --bridge-script " + HJARL_SOURCE_DIR +
      "/robot_bridge/scripts/seven_games.sh --domain " + domain;
  ASSERT_EQ(test::run_command(command + " 2>" + (dir / "stderr1.txt").string()), 0) << read_text(dir / "stderr1.txt");
  const auto e = json::parse(read_text(out / "experiment.json"));
  EXPECT_EQ(e["experiment"], "reach-avoid-dubins");
  EXPECT_EQ(e["steps"], 4096);
  EXPECT_EQ(e["seed"], 2);
  EXPECT_EQ(e["robots"], "sim");
  EXPECT_TRUE(e.contains("git_revision"));
  EXPECT_FALSE(e.contains("hj_check"));
  ASSERT_EQ(e["methods"].size(), 2u);
  const auto& pursuit = e["methods"][0];
  const auto& hjarl_row = e["methods"][1];
  EXPECT_EQ(pursuit["name"], "pursuit");
  EXPECT_EQ(hjarl_row["name"], "hjarl");
  EXPECT_FALSE(hjarl_row["reused"].get<bool>());
  // Head-on at 0.8 m: the pursuit defender captures in both places it played.
  EXPECT_EQ(pursuit["inprocess"]["captures"], 2);
  EXPECT_EQ(pursuit["sim"]["captures"], 2);
  for (const char* where : {"inprocess", "sim"}) {
    ASSERT_EQ(hjarl_row[where]["games"].size(), 2u) << where;
    for (const auto& g : hjarl_row[where]["games"]) {
      const std::string o = g["outcome"];
      EXPECT_TRUE(o == "captured" || o == "attacker_arrived" || o == "time_limit") << o;
    }
    EXPECT_TRUE(fs::exists(out / hjarl_row[where]["file"].get<std::string>())) << where;
  }
  // The robots' game 2 started where the protocol put it (the simulator spawns the robots exactly there).
  const auto& g2 = pursuit["sim"]["games"][1];
  EXPECT_EQ(g2["game"], 2);
  EXPECT_NEAR(g2["initial_state"][1].get<double>(), -0.6, 0.02);
  EXPECT_NEAR(g2["initial_state"][3].get<double>(), 0.2, 0.02);
  EXPECT_EQ(hjarl_row["hj_random_starts"]["episodes"], 10);
  const std::string md = read_text(out / "REPORT.md");
  EXPECT_NE(md.find("| pursuit (rehearsal) (reference) | 2/2 | 2/2 |"), std::string::npos) << md;
  EXPECT_NE(md.find("6/7"), std::string::npos);
  const cv::Mat fig = cv::imread((out / "trajectories.png").string());
  EXPECT_FALSE(fig.empty());

  const auto stamp_time = fs::last_write_time(out / "robots" / "hjarl" / "stamp.json");
  ASSERT_EQ(test::run_command(command + " 2>" + (dir / "stderr2.txt").string()), 0) << read_text(dir / "stderr2.txt");
  const auto e2 = json::parse(read_text(out / "experiment.json"));
  EXPECT_TRUE(e2["methods"][1]["reused"].get<bool>());
  EXPECT_TRUE(e2["methods"][1]["sim"]["reused"].get<bool>());
  EXPECT_EQ(e2["methods"][1]["sim"]["games"], e["methods"][1]["sim"]["games"]);
  EXPECT_EQ(e2["methods"][1]["inprocess"], e["methods"][1]["inprocess"]);  // the same policy, the same games
  EXPECT_EQ(fs::last_write_time(out / "robots" / "hjarl" / "stamp.json"), stamp_time);
}
