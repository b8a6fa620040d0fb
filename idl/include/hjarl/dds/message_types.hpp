#pragma once
// Every wire type with its fastddsgen type support, and the names of the project's topics.
#include "builtin_interfaces/msg/TimePubSubTypes.h"
#include "geometry_msgs/msg/TwistPubSubTypes.h"
#include "hjarl/msg/ExperienceBatchPubSubTypes.h"
#include "hjarl/msg/GridSnapshotPubSubTypes.h"
#include "hjarl/msg/HeartbeatPubSubTypes.h"
#include "hjarl/msg/LearnerStatsPubSubTypes.h"
#include "hjarl/msg/PolicyWeightsPubSubTypes.h"
#include "hjarl/msg/ValueFunctionCatalogPubSubTypes.h"
#include "hjarl/msg/ValueQueryPubSubTypes.h"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "std_msgs/msg/BoolPubSubTypes.h"
#include "hjarl/dds/participant.hpp"

#define HJARL_DDS_TOPIC_TYPE(T)      \
  template <>                        \
  struct hjarl::dds::TopicTypeOf<T> { \
    using type = T##PubSubType;      \
  };

HJARL_DDS_TOPIC_TYPE(geometry_msgs::msg::Twist)
HJARL_DDS_TOPIC_TYPE(nav_msgs::msg::Odometry)
HJARL_DDS_TOPIC_TYPE(std_msgs::msg::Bool)
HJARL_DDS_TOPIC_TYPE(hjarl::msg::Heartbeat)
HJARL_DDS_TOPIC_TYPE(hjarl::msg::ValueFunctionCatalog)
HJARL_DDS_TOPIC_TYPE(hjarl::msg::ValueQueryRequest)
HJARL_DDS_TOPIC_TYPE(hjarl::msg::ValueQueryReply)
HJARL_DDS_TOPIC_TYPE(hjarl::msg::SnapshotRequest)
HJARL_DDS_TOPIC_TYPE(hjarl::msg::SnapshotChunk)
HJARL_DDS_TOPIC_TYPE(hjarl::msg::PolicyWeights)
HJARL_DDS_TOPIC_TYPE(hjarl::msg::ExperienceBatch)
HJARL_DDS_TOPIC_TYPE(hjarl::msg::LearnerStats)
#undef HJARL_DDS_TOPIC_TYPE

namespace hjarl::dds::topics {
inline constexpr const char* kHeartbeat = "hjarl/heartbeat";
inline constexpr const char* kWeights = "hjarl/weights";
inline constexpr const char* kExperience = "hjarl/experience";
inline constexpr const char* kLearnerStats = "hjarl/learner/stats";
inline constexpr const char* kValueFunctionCatalog = "hjarl/value_functions/catalog";
// Services: <name>/request and <name>/reply.
inline constexpr const char* kValueQueryService = "hjarl/value_functions/query";
inline constexpr const char* kSnapshotService = "hjarl/value_functions/snapshot";
}  // namespace hjarl::dds::topics
