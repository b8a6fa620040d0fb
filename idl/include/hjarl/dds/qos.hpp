#pragma once
// QoS of every kind of topic hjarl uses, in one place. Every policy that matters is set explicitly, so a
// Fast DDS default or an XML profile never decides reliability or durability behind the code's back.
//
//   kind          reliability  durability       history               why
//   weights       reliable     transient-local  keep-last 1           late-joining workers get the latest version
//   experience    reliable     volatile         keep-all, limited     no step lost; a full queue blocks the writer
//   catalog       reliable     transient-local  keep-last 1           late clients learn what the service serves
//   request       reliable     volatile         keep-all, limited     queries and snapshot requests
//   reply         reliable     volatile         keep-all, limited     replies (and snapshot chunks) for them
//   status        reliable     transient-local  keep-last 1           learner stats, heartbeats: the latest matters
//   ros2_default  reliable     volatile         keep-last 10          ROS 2's default (cmd_vel, odom)
//   ros2_sensor   best-effort  volatile         keep-last 5           ROS 2's sensor-data profile
// Project topics use liveliness AUTOMATIC with a short lease, so a crashed peer is reported in about a second.
#include <string_view>

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/qos/TopicQos.hpp>

namespace hjarl::dds {

enum class TopicKind { weights, experience, catalog, request, reply, status, ros2_default, ros2_sensor };

std::string_view to_string(TopicKind kind);

eprosima::fastdds::dds::TopicQos topic_qos(TopicKind kind);
eprosima::fastdds::dds::DataWriterQos writer_qos(TopicKind kind);
eprosima::fastdds::dds::DataReaderQos reader_qos(TopicKind kind);

// Lease of the liveliness of project writers (seconds).
inline constexpr double kLivelinessLeaseSeconds = 1.0;
// How long a reliable keep-all writer waits for room before write() fails (seconds).
inline constexpr double kMaxBlockingSeconds = 2.0;

}  // namespace hjarl::dds
