#include "hjarl/bridge/safety.hpp"

#include <cmath>

namespace hjarl::bridge {

std::string_view stop_reason_name(StopReason r) {
  switch (r) {
    case StopReason::none: return "none";
    case StopReason::stale_odometry: return "stale_odometry";
    case StopReason::invalid_odometry: return "invalid_odometry";
    case StopReason::odometry_jump: return "odometry_jump";
    case StopReason::out_of_arena: return "out_of_arena";
    case StopReason::game_over: return "game_over";
    case StopReason::estop: return "estop";
    case StopReason::shutdown: return "shutdown";
  }
  return "?";
}

std::string_view robot_name(int robot) {
  return robot == kDefender ? "defender" : robot == kAttacker ? "attacker" : "none";
}

bool odometry_values_valid(const double* numbers, int count, const Quaternion& q) {
  for (int i = 0; i < count; ++i)
    if (!std::isfinite(numbers[i])) return false;
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  return std::isfinite(n) && std::fabs(n - 1.0) < 0.01;
}

void SafetySupervisor::reset(double now) {
  reason_ = StopReason::none;
  robot_ = kNoRobot;
  tracks_ = {};
  start_ = now;
}

void SafetySupervisor::trip(StopReason reason, int robot) {
  if (reason_ != StopReason::none) return;  // the first reason stays
  reason_ = reason;
  robot_ = robot;
}

void SafetySupervisor::on_reading(int robot, const OdometryReading& r) {
  Track& t = tracks_[static_cast<std::size_t>(robot)];
  if (!r.valid || !std::isfinite(r.pose.x) || !std::isfinite(r.pose.y) || !std::isfinite(r.pose.yaw)) {
    trip(StopReason::invalid_odometry, robot);
    return;  // an invalid reading neither refreshes the robot nor becomes the reference for jumps
  }
  if (t.has) {
    const double dt = std::fmax(0.0, r.receive_time - t.last.receive_time);
    const double moved = std::hypot(r.pose.x - t.last.pose.x, r.pose.y - t.last.pose.y);
    const double turned = std::fabs(wrap_angle(r.pose.yaw - t.last.pose.yaw));
    if (moved > limits_.max_jump + limits_.jump_speed * dt ||
        turned > limits_.max_heading_jump + limits_.jump_turn_rate * dt)
      trip(StopReason::odometry_jump, robot);
  }
  const double h = limits_.arena_half_width + limits_.arena_margin;
  if (std::fabs(r.pose.x) > h || std::fabs(r.pose.y) > h) trip(StopReason::out_of_arena, robot);
  t.has = true;
  t.last = r;
}

bool SafetySupervisor::check(double now) {
  for (int robot : {kDefender, kAttacker}) {
    const Track& t = tracks_[static_cast<std::size_t>(robot)];
    // A robot with no reading since the game's start counts from the start.
    const double last = t.has ? t.last.receive_time : start_;
    if (now - last > limits_.stale_after) trip(StopReason::stale_odometry, robot);
  }
  return stopped();
}

}  // namespace hjarl::bridge
