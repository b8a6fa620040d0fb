#pragma once
// The safety supervisor: decides when both robots must be stopped. A TurtleBot3 keeps driving its last
// command forever, so every way a game can go wrong has to end in an explicit zero command.
//
// Stop conditions (StopReason), each latched: once tripped the supervisor stays stopped until reset() (a new
// game), whatever the odometry does afterwards; a robot that vanished and came back is not trusted mid-game.
//   stale_odometry    a robot's last odometry was received more than `stale_after` seconds ago (0.5 s)
//   invalid_odometry  a reading with NaN/inf or a non-unit quaternion
//   odometry_jump     between consecutive readings the position moved more than
//                       max_jump + jump_speed x (time between them)  (default 0.15 m + 0.44 m/s x dt: twice the
//                       Burger's top speed, so real motion never trips it at any rate) or the heading more than
//                       max_heading_jump + jump_turn_rate x dt (0.8 rad + 5.68 rad/s x dt)
//   out_of_arena      a robot's game-frame position outside [-h - margin, h + margin]^2 (h = 1.1 m)
//   game_over         the referee ended the game (capture, arrival, time limit)
//   estop             the e-stop topic was triggered
//   shutdown          the process is exiting (SIGINT/SIGTERM)
// The first reason is kept (and the robot it concerns, for the odometry reasons); later ones do not overwrite it.
//
// Call order: reset(now) at the game's start (after both robots' first readings), then on_reading() for every
// odometry sample as it arrives and check(now) before every command; trip() for the external reasons.
#include <array>
#include <string_view>

#include "hjarl/bridge/geometry.hpp"

namespace hjarl::bridge {

enum class StopReason { none, stale_odometry, invalid_odometry, odometry_jump, out_of_arena, game_over, estop, shutdown };
std::string_view stop_reason_name(StopReason r);

enum Robot : int { kDefender = 0, kAttacker = 1 };
inline constexpr int kNoRobot = -1;
std::string_view robot_name(int robot);

// One odometry sample, already mapped to the game frame. `valid` is false when the raw message held
// NaN/inf or a quaternion far from unit norm (then `pose` is meaningless).
struct OdometryReading {
  double receive_time = 0.0;  // seconds, the bridge's steady clock
  Pose2D pose;                // game frame
  bool valid = true;
};

// Validity of a raw odometry pose: every number finite and | |q| - 1 | < 0.01 (a zero or garbage
// quaternion has no yaw).
bool odometry_values_valid(const double* numbers, int count, const Quaternion& q);

struct SafetyLimits {
  double stale_after = 0.5;           // s
  double arena_half_width = 1.1;      // m
  double arena_margin = 0.0;          // m beyond the arena before tripping
  double max_jump = 0.15;             // m
  double jump_speed = 2.0 * 0.22;     // m/s
  double max_heading_jump = 0.8;      // rad
  double jump_turn_rate = 2.0 * 2.84; // rad/s
};

class SafetySupervisor {
 public:
  explicit SafetySupervisor(SafetyLimits limits = {}) : limits_(limits) {}
  const SafetyLimits& limits() const { return limits_; }

  // Starts a game: clears the latch and the history; robots count as fresh from `now`.
  void reset(double now);
  // Checks one reading of `robot` (kDefender, kAttacker): validity, jump against the previous one, arena.
  void on_reading(int robot, const OdometryReading& r);
  // Staleness at `now`; returns stopped().
  bool check(double now);
  // An external reason (game_over, estop, shutdown).
  void trip(StopReason reason, int robot = kNoRobot);

  bool stopped() const { return reason_ != StopReason::none; }
  StopReason reason() const { return reason_; }
  int robot() const { return robot_; }  // the robot the reason concerns, or kNoRobot

 private:
  SafetyLimits limits_;
  StopReason reason_ = StopReason::none;
  int robot_ = kNoRobot;
  struct Track {
    bool has = false;
    OdometryReading last;
  };
  std::array<Track, 2> tracks_{};
  double start_ = 0.0;
};

}  // namespace hjarl::bridge
