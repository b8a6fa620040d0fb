#pragma once
// The simulated TurtleBot3 Burger's kinematics: a unicycle driving the last command it received (as the real
// firmware does: no command timeout), after the firmware's clamping (0.22 m/s, 2.84 rad/s) and 0.01
// resolution. With (v, w) constant over a step the motion is an exact circular arc of radius v / w:
//   x += v/w (sin(th + w dt) - sin th),  y -= v/w (cos(th + w dt) - cos th),  th += w dt
// (a straight segment when |w dt| is negligible), so the model has no discretisation error at any rate.
#include "hjarl/bridge/commands.hpp"
#include "hjarl/bridge/geometry.hpp"

namespace hjarl::bridge {

class UnicycleRobot {
 public:
  explicit UnicycleRobot(Pose2D initial = {}) : pose_(initial) { pose_.yaw = wrap_angle(pose_.yaw); }

  // Stores a received command as the firmware would: clamped to the hardware limits and quantised.
  // Non-finite components become 0.
  void command(const Command& received);
  const Command& applied() const { return applied_; }
  const Pose2D& pose() const { return pose_; }
  void set_pose(const Pose2D& p) { pose_ = {p.x, p.y, wrap_angle(p.yaw)}; }
  // Drives the applied command for dt seconds.
  void step(double dt);

 private:
  Pose2D pose_;
  Command applied_;
};

}  // namespace hjarl::bridge
