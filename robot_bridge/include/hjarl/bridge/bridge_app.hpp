#pragma once
// hjarl-bridge's application object: plays games between two ROS 2 robots over plain DDS. main() parses the
// CLI into BridgeOptions, builds the app and routes SIGINT/SIGTERM to stop().
//
// Topics (ROS 2 default QoS: reliable, volatile, keep-last 10): rt/<defender_ns>/odom and rt/<attacker_ns>/odom
// in, rt/<defender_ns>/cmd_vel out, rt/<attacker_ns>/cmd_vel out unless the attacker is manual. The e-stop
// topic (default rt/hjarl/estop, ROS 2 default QoS) carries std_msgs/Bool (std_msgs::msg::dds_::Bool_): a sample
// with data true stops both robots and latches until the bridge is restarted; false is ignored (from ROS 2:
// `ros2 topic pub --once /hjarl/estop std_msgs/msg/Bool "{data: true}"`).
//
// run() ticks at `rate` Hz (20) through GameRunner, each tick right after both robots' odometry arrived; every game goes to `log_path` as one JSON line and its
// summary to stdout. Exit paths all send zero to every commanded robot and wait (up to 1 s) for the zero to
// be acknowledged before the writers go away.
#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "hjarl/bridge/game.hpp"
#include "hjarl/bridge/geometry.hpp"
#include "hjarl/dds/participant.hpp"

namespace hjarl::bridge {

struct BridgeOptions {
  int domain_id = 0;
  dds::Transport transport = dds::Transport::automatic;
  std::string profiles_file;
  std::string defender_ns = "tb3_0";
  std::string attacker_ns = "tb3_1";
  ArenaFrame defender_frame, attacker_frame;
  GameConfig game;
  std::string defender = "pursuit";   // pursuit | a policy folder
  std::string attacker = "scripted";  // hj | scripted | manual
  std::filesystem::path value_function;  // attacker hj: dubins_1v0 file
  std::string estop_topic = "rt/hjarl/estop";
  std::filesystem::path log_path = "bridge_games.jsonl";
  int games = 1;
  // Protocol mode: game k waits for the robots at starts[k-1] (GameRunner::require_start); games = starts.size().
  std::vector<GameState> starts;
  double start_tolerance_xy = 0.10, start_tolerance_heading = 0.35;
  // s of zero commands before the next game may start; it starts as soon as the robots then stand in a valid
  // start state (start_problem()), so reposition them (teleop) within the pause.
  double pause_between_games = 10.0;
  double start_timeout = 30.0;       // s to wait for both robots' odometry before giving up
  double rate = 20.0;                // Hz
};

// Exit codes of run().
inline constexpr int kExitGamesPlayed = 0;    // every game ended by the game's rules
inline constexpr int kExitSafetyStop = 3;     // a game was aborted (stale/invalid/jumping odometry, arena, e-stop, signal)
inline constexpr int kExitNoOdometry = 4;     // no fresh odometry or no valid start state within start_timeout

class BridgeApp {
 public:
  explicit BridgeApp(BridgeOptions options);  // builds the controllers: throws naming a bad policy or value function
  ~BridgeApp();
  int run();
  void stop() { stop_requested_.store(true); }  // async-signal-safe

 private:
  BridgeOptions options_;
  std::unique_ptr<TurnController> defender_, attacker_;
  std::atomic<bool> stop_requested_{false};
  static_assert(std::atomic<bool>::is_always_lock_free);
};

}  // namespace hjarl::bridge
