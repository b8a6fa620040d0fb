#pragma once
// One game of the Dubins reach-avoid game played by two robots, without any DDS: odometry readings in,
// commands out, safety decided by the SafetySupervisor, one GameRecord per game.
//
// Phases:
//   waiting   until both robots have a fresh valid reading (younger than stale_after) that makes a valid
//             start state (start_problem() is empty: both inside the arena, the attacker outside the
//             destination, the robots more than the capture radius apart); zero commands are sent meanwhile
//             for the first `kWaitingZeroSeconds` of the wait (a robot may still be driving a previous
//             process's command), then nothing, so that an operator can drive the robots to their starts by
//             teleop without the bridge fighting it
//   playing   every tick: supervisor check (staleness), referee (arrival first, then capture, then the time
//             limit, as the environment), the controllers' turns clamped and quantised; any stop reason ends
//             the game with zero commands
//   finished  zero commands forever (the process sends them until it exits)
// linear.x is the game's constant speed (0.22 m/s) while playing.
//
// Not thread-safe: the DDS wiring serialises on_reading() and tick() with one mutex.
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hjarl/bridge/commands.hpp"
#include "hjarl/bridge/controllers.hpp"
#include "hjarl/bridge/safety.hpp"
#include "hjarl/sim/environment.hpp"
#include "hjarl/sim/reach_avoid_dubins.hpp"

namespace hjarl::bridge {

struct GameConfig {
  sim::ReachAvoidDubinsConfig game;   // speed, turn rates, capture radius, destinations, dt, max_steps, arena
  CommandLimits defender_limits;      // max_angular = the turn rate (default 1.0, hardware 2.84)
  CommandLimits attacker_limits;
  SafetyLimits safety;
};

// Outcome of a state by the game's rules: arrival (attacker in a destination) first, then capture
// (|pA - pD| <= capture radius), then the time limit (elapsed >= max_steps x dt); running otherwise.
sim::Outcome referee(const sim::ReachAvoidDubinsConfig& game, const GameState& s, double elapsed);

// Why `s` cannot start a game ("" when it can): a robot outside the arena, the attacker already in a
// destination, or the robots within capture range.
std::string start_problem(const sim::ReachAvoidDubinsConfig& game, const GameState& s);

struct GameStep {
  double t = 0.0;                   // s since the game's start
  GameState state{};                // game frame
  Command defender, attacker;       // as sent (clamped, quantised)
  std::array<double, 2> odometry_age{};  // s between each robot's last reading and this command
};

struct GameRecord {
  int game = 0;                     // 1, 2, ... within the process
  std::string defender, attacker;   // controller names ("manual" when observed only)
  GameState initial_state{};
  std::vector<GameStep> steps;
  std::string outcome;              // captured | attacker_arrived | time_limit | aborted
  StopReason stop_reason = StopReason::none;
  int stop_robot = kNoRobot;
  double duration = 0.0;
  nlohmann::json to_json() const;   // one line of the games log
};

enum class Phase { waiting, playing, finished };

inline constexpr double kWaitingZeroSeconds = 1.0;

struct TickOutput {
  bool send = true;             // false: publish nothing this tick (waiting, after the first second)
  Command defender, attacker;   // to send now
  bool send_attacker = true;    // false in manual mode: the bridge never commands the attacker
  Phase phase = Phase::waiting;
  bool game_ended = false;      // this tick ended the game: record() is complete
};

class GameRunner {
 public:
  // attacker == nullptr: manual attacker (observed only).
  GameRunner(GameConfig config, std::unique_ptr<TurnController> defender, std::unique_ptr<TurnController> attacker,
             int game_number = 1);

  void on_reading(int robot, const OdometryReading& r);
  void trip(StopReason reason) { pending_trip_ = pending_trip_ == StopReason::none ? reason : pending_trip_; }
  TickOutput tick(double now);

  // Protocol games (the 7 starts of REFERENCE.md 2): the next game starts only once both robots stand within
  // `tolerance_xy` m and `tolerance_heading` rad of `start` (game frame) and have moved less than 2 cm for
  // `settle` s (the operator has let go of the teleop). nullopt: any valid start state, at once.
  struct RequiredStart {
    GameState state{};
    double tolerance_xy = 0.10;
    double tolerance_heading = 0.35;
    double settle = 1.0;
  };
  void require_start(std::optional<RequiredStart> start) { required_ = start; }

  Phase phase() const { return phase_; }
  // While waiting with both robots reporting: why their state cannot start a game ("" otherwise).
  const std::string& waiting_for() const { return waiting_for_; }
  const GameRecord& record() const { return record_; }
  const SafetySupervisor& supervisor() const { return supervisor_; }
  // Starts another game (new record, supervisor reset at the next start) with the same controllers.
  void next_game();

 private:
  GameState current_state() const;
  std::string away_from_start(const GameState& s, double now);
  void finish(double now);

  GameConfig config_;
  std::unique_ptr<TurnController> defender_, attacker_;
  SafetySupervisor supervisor_;
  Phase phase_ = Phase::waiting;
  std::array<std::optional<OdometryReading>, 2> latest_{};
  StopReason pending_trip_ = StopReason::none;
  double start_ = 0.0;
  std::string waiting_for_;
  std::optional<RequiredStart> required_;
  double settle_since_ = -1.0;
  double waiting_since_ = -1.0;
  GameState settle_state_{};
  GameRecord record_;
};

}  // namespace hjarl::bridge
