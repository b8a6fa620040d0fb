// The ROS 2 types serialise to the bytes a ROS 2 node (rmw_fastrtps, CDR little endian) puts on the wire.
// The expected byte vectors are built by hand from the CDR rules (XCDR1): a 4-byte encapsulation header
// {0x00, 0x01, 0x00, 0x00} (CDR_LE), then each primitive aligned to its size relative to the first byte
// after the header; a string is a uint32 length that counts the terminating NUL, the characters and the NUL.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <fastrtps/rtps/common/SerializedPayload.h>

#include "nav_msgs/msg/Odometry.h"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "geometry_msgs/msg/Twist.h"
#include "geometry_msgs/msg/TwistPubSubTypes.h"
#include "std_msgs/msg/Bool.h"
#include "std_msgs/msg/BoolPubSubTypes.h"

namespace {

// Little-endian CDR writer for the expected bytes (independent of Fast CDR).
class CdrBytes {
 public:
  CdrBytes() : bytes_{0x00, 0x01, 0x00, 0x00} {}
  void align(std::size_t n) {
    while ((bytes_.size() - 4) % n) bytes_.push_back(0);
  }
  template <class T>
  void put(T v) {
    align(sizeof(T));
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof(T));  // this test runs on little-endian x86-64 / arm64
    bytes_.insert(bytes_.end(), raw, raw + sizeof(T));
  }
  void put_string(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size() + 1));
    bytes_.insert(bytes_.end(), s.begin(), s.end());
    bytes_.push_back(0);
  }
  const std::vector<unsigned char>& bytes() const { return bytes_; }

 private:
  std::vector<unsigned char> bytes_;
};

template <class PubSubType, class Message>
std::vector<unsigned char> serialize(Message& message) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize);
  EXPECT_TRUE(type.serialize(&message, &payload));
  return {payload.data, payload.data + payload.length};
}

template <class PubSubType, class Message>
Message deserialize(const std::vector<unsigned char>& bytes) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  Message out;
  EXPECT_TRUE(type.deserialize(&payload, &out));
  return out;
}

TEST(Ros2Cdr, TypeNamesAreRos2s) {
  EXPECT_STREQ(geometry_msgs::msg::TwistPubSubType().getName(), "geometry_msgs::msg::dds_::Twist_");
  EXPECT_STREQ(nav_msgs::msg::OdometryPubSubType().getName(), "nav_msgs::msg::dds_::Odometry_");
  EXPECT_STREQ(std_msgs::msg::BoolPubSubType().getName(), "std_msgs::msg::dds_::Bool_");
}

TEST(Ros2Cdr, TwistBytes) {
  geometry_msgs::msg::Twist twist;
  twist.linear().x(0.22);
  twist.linear().y(-1.5);
  twist.linear().z(3.0);
  twist.angular().x(1e-3);
  twist.angular().y(-0.0);
  twist.angular().z(-2.84);
  CdrBytes expected;
  for (double v : {0.22, -1.5, 3.0, 1e-3, -0.0, -2.84}) expected.put(v);
  ASSERT_EQ(expected.bytes().size(), 4u + 48u);
  EXPECT_EQ(serialize<geometry_msgs::msg::TwistPubSubType>(twist), expected.bytes());

  const auto back = deserialize<geometry_msgs::msg::TwistPubSubType, geometry_msgs::msg::Twist>(expected.bytes());
  EXPECT_EQ(back.linear().x(), 0.22);
  EXPECT_EQ(back.angular().z(), -2.84);
  EXPECT_TRUE(std::signbit(back.angular().y()));
}

TEST(Ros2Cdr, OdometryBytes) {
  nav_msgs::msg::Odometry odom;
  odom.header().stamp().sec(1765532400);
  odom.header().stamp().nanosec(123456789u);
  odom.header().frame_id("odom");
  odom.child_frame_id("base_footprint");
  auto& pose = odom.pose().pose();
  pose.position().x(0.5);
  pose.position().y(-0.25);
  pose.position().z(0.0);
  pose.orientation().x(0.0);
  pose.orientation().y(0.0);
  pose.orientation().z(0.38268343236508984);
  pose.orientation().w(0.9238795325112867);
  for (int i = 0; i < 36; ++i) odom.pose().covariance()[i] = i == 0 ? 1e-5 : 0.001 * i;
  odom.twist().twist().linear().x(0.22);
  odom.twist().twist().angular().z(-1.0);
  for (int i = 0; i < 36; ++i) odom.twist().covariance()[i] = -0.5 * i;

  CdrBytes expected;
  expected.put<std::int32_t>(1765532400);
  expected.put<std::uint32_t>(123456789u);
  expected.put_string("odom");
  expected.put_string("base_footprint");  // length at offset 20 after 3 bytes of padding
  for (double v : {0.5, -0.25, 0.0, 0.0, 0.0, 0.38268343236508984, 0.9238795325112867}) expected.put(v);
  for (int i = 0; i < 36; ++i) expected.put(i == 0 ? 1e-5 : 0.001 * i);
  for (double v : {0.22, 0.0, 0.0, 0.0, 0.0, -1.0}) expected.put(v);
  for (int i = 0; i < 36; ++i) expected.put(-0.5 * i);
  // 8 (stamp) + 9 ("odom") + 3 (pad) + 19 ("base_footprint") + 1 (pad) + 56 (pose) + 288 + 48 + 288
  ASSERT_EQ(expected.bytes().size(), 4u + 720u);
  EXPECT_EQ(serialize<nav_msgs::msg::OdometryPubSubType>(odom), expected.bytes());

  const auto back = deserialize<nav_msgs::msg::OdometryPubSubType, nav_msgs::msg::Odometry>(expected.bytes());
  EXPECT_EQ(back.header().frame_id(), "odom");
  EXPECT_EQ(back.child_frame_id(), "base_footprint");
  EXPECT_EQ(back.header().stamp().nanosec(), 123456789u);
  EXPECT_EQ(back.pose().pose().orientation().w(), 0.9238795325112867);
  EXPECT_EQ(back.twist().covariance()[35], -17.5);
}

TEST(Ros2Cdr, BoolBytes) {
  // std_msgs/Bool (the bridge's e-stop): one octet, 1 for true and 0 for false, right after the header.
  for (const bool value : {true, false}) {
    std_msgs::msg::Bool b;
    b.data(value);
    CdrBytes expected;
    expected.put<std::uint8_t>(value ? 1 : 0);
    ASSERT_EQ(expected.bytes().size(), 4u + 1u);
    EXPECT_EQ(serialize<std_msgs::msg::BoolPubSubType>(b), expected.bytes()) << value;
    EXPECT_EQ((deserialize<std_msgs::msg::BoolPubSubType, std_msgs::msg::Bool>(expected.bytes()).data()), value);
  }
  EXPECT_FALSE(std_msgs::msg::Bool().data());  // default-constructed: no stop
}

}  // namespace
