#pragma once
// hjarl-tb3-sim's application object: one simulated TurtleBot3 Burger per namespace, speaking the robot's
// ROS 2 topics over plain DDS (ROS 2 default QoS): nav_msgs/Odometry on rt/<ns>/odom at `odom_rate` Hz
// (frame ids "<ns>/odom" and "<ns>/base_footprint", header stamps from the system clock as ROS time, pose with
// the yaw quaternion, twist = the applied command) and geometry_msgs/Twist on rt/<ns>/cmd_vel. Each robot is
// a UnicycleRobot stepped at `physics_rate` Hz: it drives its last command forever, as the firmware does.
// Optional faults (SimFault), odometry noise (Gaussian on the published x, y and yaw; the true pose is unaffected) and
// latency (each message is published `latency` s after it was measured).
//
// stdout: one JSON line {"ready": ...} once every endpoint exists, and at exit one line per robot with its
// final true pose and the last command it received ("last_command"), so a test can read what the robot saw,
// and the latency from publishing odometry to the next command's arrival ("odom_to_command_*_ms": the
// bridge's whole loop as the robot sees it; with --latency the added delay is not included).
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "hjarl/bridge/geometry.hpp"
#include "hjarl/dds/participant.hpp"

namespace hjarl::bridge {

struct SimRobotOptions {
  std::string ns;
  Pose2D initial;  // in the robot's odometry frame
};

// A fault to rehearse the bridge's safety stops, from `at` seconds after the start:
//   nan          the robot's odometry carries NaN positions from then on
//   silence      the robot publishes no more odometry (the process lives on: the other robots keep reporting)
//   push:DX,DY   the robot is moved by (DX, DY) m once, as if picked up or kicked (its odometry jumps)
struct SimFault {
  enum class Kind { nan, silence, push };
  std::string ns;
  Kind kind = Kind::nan;
  double at = 0.0;
  double dx = 0.0, dy = 0.0;
};
// "NS:KIND@T" (e.g. "tb3_1:push:0.5,0@2.0"); throws std::invalid_argument naming --fault and the text.
SimFault parse_fault(const std::string& text);

struct Tb3SimOptions {
  int domain_id = 0;
  dds::Transport transport = dds::Transport::automatic;
  std::string profiles_file;
  std::vector<SimRobotOptions> robots;
  double odom_rate = 20.0;     // Hz
  double physics_rate = 200.0; // Hz
  double noise_xy = 0.0;       // m, standard deviation
  double noise_yaw = 0.0;      // rad
  double latency = 0.0;        // s
  std::uint64_t seed = 1;
  double duration = 0.0;       // s; 0 runs until stopped
  std::vector<SimFault> faults;

  void validate() const;  // throws std::invalid_argument naming the flag
};

class Tb3SimApp {
 public:
  explicit Tb3SimApp(Tb3SimOptions options);
  int run();
  void stop() { stop_requested_.store(true); }  // async-signal-safe

 private:
  Tb3SimOptions options_;
  std::atomic<bool> stop_requested_{false};
};

}  // namespace hjarl::bridge
