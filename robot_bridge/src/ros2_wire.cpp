#include "hjarl/bridge/ros2_wire.hpp"

#include <cctype>
#include <cmath>
#include <stdexcept>

namespace hjarl::bridge {

std::string normalise_namespace(const std::string& ns) {
  std::size_t b = 0, e = ns.size();
  while (b < e && ns[b] == '/') ++b;
  while (e > b && ns[e - 1] == '/') --e;
  std::string out = ns.substr(b, e - b);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const char c = out[i];
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '_' || (c == '/' && out[i - 1] != '/');
    if (!ok) throw std::invalid_argument("namespace \"" + ns + "\": character '" + std::string(1, c) +
                                         "' is not allowed in a ROS 2 name (letters, digits, '_', '/')");
  }
  if (!out.empty() && std::isdigit(static_cast<unsigned char>(out[0])))
    throw std::invalid_argument("namespace \"" + ns + "\": a ROS 2 name must not start with a digit");
  return out;
}

std::string ros2_topic(const std::string& ns, const std::string& leaf) {
  const std::string n = normalise_namespace(ns);
  return n.empty() ? "rt/" + leaf : "rt/" + n + "/" + leaf;
}

OdometryReading reading_from_odometry(const nav_msgs::msg::Odometry& odom, const ArenaFrame& frame, double receive_time) {
  const auto& p = odom.pose().pose().position();
  const auto& o = odom.pose().pose().orientation();
  const auto& tw = odom.twist().twist();
  const Quaternion q{o.x(), o.y(), o.z(), o.w()};
  const double numbers[] = {p.x(), p.y(), p.z(), o.x(), o.y(), o.z(), o.w(),
                            tw.linear().x(), tw.linear().y(), tw.angular().z()};
  OdometryReading r;
  r.receive_time = receive_time;
  r.valid = odometry_values_valid(numbers, static_cast<int>(std::size(numbers)), q);
  r.pose = r.valid ? frame.to_game({p.x(), p.y(), yaw_of(q)}) : Pose2D{NAN, NAN, NAN};
  return r;
}

geometry_msgs::msg::Twist twist_of(const Command& c) {
  geometry_msgs::msg::Twist t;  // every other component is zero: a Burger has no lateral or roll motion
  t.linear().x(c.linear);
  t.angular().z(c.angular);
  return t;
}

Command command_of(const geometry_msgs::msg::Twist& t) { return {t.linear().x(), t.angular().z()}; }

void fill_odometry(nav_msgs::msg::Odometry& odom, const Pose2D& pose, const Command& velocity, double stamp_seconds,
                   const std::string& frame_id, const std::string& child_frame_id) {
  const double sec = std::floor(stamp_seconds);
  odom.header().stamp().sec(static_cast<int32_t>(sec));
  odom.header().stamp().nanosec(static_cast<uint32_t>(std::fmin(999999999.0, (stamp_seconds - sec) * 1e9)));
  odom.header().frame_id(frame_id);
  odom.child_frame_id(child_frame_id);
  auto& p = odom.pose().pose();
  p.position().x(pose.x);
  p.position().y(pose.y);
  p.position().z(0.0);
  const Quaternion q = quaternion_of_yaw(pose.yaw);
  p.orientation().x(q.x);
  p.orientation().y(q.y);
  p.orientation().z(q.z);
  p.orientation().w(q.w);
  auto& t = odom.twist().twist();
  t.linear().x(velocity.linear);
  t.linear().y(0.0);
  t.linear().z(0.0);
  t.angular().x(0.0);
  t.angular().y(0.0);
  t.angular().z(velocity.angular);
  // Diagonal covariances in the order (x, y, z, roll, pitch, yaw); the unobservable ones large, as
  // differential-drive odometry publishers do.
  std::array<double, 36> cov{};
  const double diag[6] = {1e-4, 1e-4, 1e6, 1e6, 1e6, 1e-3};
  for (int i = 0; i < 6; ++i) cov[static_cast<std::size_t>(7 * i)] = diag[i];
  odom.pose().covariance(cov);
  odom.twist().covariance(cov);
}

}  // namespace hjarl::bridge
