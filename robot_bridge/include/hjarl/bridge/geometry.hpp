#pragma once
// Odometry frames and the game frame of the Dubins reach-avoid game (REFERENCE.md 2).
//
// The game is played in a 2 m x 2 m arena, coordinates [-1.1, 1.1]^2 (the value function's grid). A robot
// reports its pose in its odometry frame; ArenaFrame says where the game frame sits in that frame: its
// origin (the arena's centre) at (origin_x, origin_y) and its x axis rotated by `rotation` (rad,
// counter-clockwise) from the odometry x axis. Then, with R(a) the rotation by a,
//   p_game  = R(-rotation) (p_odom - origin),      th_game = wrap(yaw_odom - rotation)
//   p_odom  = origin + R(rotation) p_game,         yaw_odom = wrap(th_game + rotation)
// Each robot may have its own frame (a TurtleBot3's odom frame starts where it was switched on).
#include <cmath>

namespace hjarl::bridge {

inline constexpr double kPi = 3.14159265358979323846;

// Wraps to [-pi, pi), as the game's headings.
inline double wrap_angle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0) a += 2.0 * kPi;
  return a - kPi;
}

struct Pose2D {
  double x = 0, y = 0, yaw = 0;
};

struct Quaternion {
  double x = 0, y = 0, z = 0, w = 1;
};

// Yaw (rotation about z) of a unit quaternion, atan2(2(wz + xy), 1 - 2(y^2 + z^2)); robots on the floor have
// roll = pitch = 0, but the general formula is used so a slightly tilted IMU fusion does not bias it.
inline double yaw_of(const Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}
// The quaternion of a pure yaw rotation: (0, 0, sin(yaw/2), cos(yaw/2)).
inline Quaternion quaternion_of_yaw(double yaw) { return {0.0, 0.0, std::sin(0.5 * yaw), std::cos(0.5 * yaw)}; }

struct ArenaFrame {
  double origin_x = 0.0;
  double origin_y = 0.0;
  double rotation = 0.0;  // rad, game x axis relative to the odometry x axis

  Pose2D to_game(const Pose2D& odom) const {
    const double dx = odom.x - origin_x, dy = odom.y - origin_y;
    const double c = std::cos(rotation), s = std::sin(rotation);
    return {c * dx + s * dy, -s * dx + c * dy, wrap_angle(odom.yaw - rotation)};
  }
  Pose2D to_odom(const Pose2D& game) const {
    const double c = std::cos(rotation), s = std::sin(rotation);
    return {origin_x + c * game.x - s * game.y, origin_y + s * game.x + c * game.y, wrap_angle(game.yaw + rotation)};
  }
};

// The frame of a robot whose odometry was zeroed (switched on) at game-frame pose `start`: a TurtleBot3's
// odometry starts at (0, 0, 0) where it boots, so placing it at a known spot of the arena fixes its frame.
// to_game((0, 0, 0)) = start: rotation = -start.yaw, origin = -R(-start.yaw) (start.x, start.y).
inline ArenaFrame frame_from_start_pose(const Pose2D& start) {
  const double c = std::cos(start.yaw), s = std::sin(start.yaw);
  return {-(c * start.x + s * start.y), -(-s * start.x + c * start.y), wrap_angle(-start.yaw)};
}

}  // namespace hjarl::bridge
