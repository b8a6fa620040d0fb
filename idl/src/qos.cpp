#include "hjarl/dds/qos.hpp"

namespace hjarl::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::Duration_t;

std::string_view to_string(TopicKind kind) {
  switch (kind) {
    case TopicKind::weights: return "weights";
    case TopicKind::experience: return "experience";
    case TopicKind::catalog: return "catalog";
    case TopicKind::request: return "request";
    case TopicKind::reply: return "reply";
    case TopicKind::status: return "status";
    case TopicKind::ros2_default: return "ros2_default";
    case TopicKind::ros2_sensor: return "ros2_sensor";
  }
  return "unknown";
}

namespace {

struct Policies {
  fdds::ReliabilityQosPolicyKind reliability;
  fdds::DurabilityQosPolicyKind durability;
  fdds::HistoryQosPolicyKind history;
  int depth;         // keep-last depth
  int max_samples;   // keep-all resource limit (samples)
  bool project;      // hjarl topic: short liveliness lease
};

Policies policies(TopicKind kind) {
  using fdds::BEST_EFFORT_RELIABILITY_QOS;
  using fdds::KEEP_ALL_HISTORY_QOS;
  using fdds::KEEP_LAST_HISTORY_QOS;
  using fdds::RELIABLE_RELIABILITY_QOS;
  using fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  using fdds::VOLATILE_DURABILITY_QOS;
  switch (kind) {
    case TopicKind::weights: return {RELIABLE_RELIABILITY_QOS, TRANSIENT_LOCAL_DURABILITY_QOS, KEEP_LAST_HISTORY_QOS, 1, 0, true};
    case TopicKind::experience: return {RELIABLE_RELIABILITY_QOS, VOLATILE_DURABILITY_QOS, KEEP_ALL_HISTORY_QOS, 0, 64, true};
    case TopicKind::catalog: return {RELIABLE_RELIABILITY_QOS, TRANSIENT_LOCAL_DURABILITY_QOS, KEEP_LAST_HISTORY_QOS, 1, 0, true};
    case TopicKind::request: return {RELIABLE_RELIABILITY_QOS, VOLATILE_DURABILITY_QOS, KEEP_ALL_HISTORY_QOS, 0, 256, true};
    case TopicKind::reply: return {RELIABLE_RELIABILITY_QOS, VOLATILE_DURABILITY_QOS, KEEP_ALL_HISTORY_QOS, 0, 256, true};
    case TopicKind::status: return {RELIABLE_RELIABILITY_QOS, TRANSIENT_LOCAL_DURABILITY_QOS, KEEP_LAST_HISTORY_QOS, 1, 0, true};
    case TopicKind::ros2_default: return {RELIABLE_RELIABILITY_QOS, VOLATILE_DURABILITY_QOS, KEEP_LAST_HISTORY_QOS, 10, 0, false};
    case TopicKind::ros2_sensor: return {BEST_EFFORT_RELIABILITY_QOS, VOLATILE_DURABILITY_QOS, KEEP_LAST_HISTORY_QOS, 5, 0, false};
  }
  return policies(TopicKind::request);
}

template <class Qos>
void apply(const Policies& p, Qos& qos) {
  qos.reliability().kind = p.reliability;
  qos.durability().kind = p.durability;
  qos.history().kind = p.history;
  if (p.history == fdds::KEEP_LAST_HISTORY_QOS) {
    qos.history().depth = p.depth;
    qos.resource_limits().max_samples = 5000;
    qos.resource_limits().max_instances = 10;
    qos.resource_limits().max_samples_per_instance = 400;
  } else {
    qos.history().depth = 1;  // ignored for keep-all
    qos.resource_limits().max_samples = p.max_samples;
    qos.resource_limits().max_instances = 1;
    qos.resource_limits().max_samples_per_instance = p.max_samples;
  }
  if (p.project) {
    qos.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
    qos.liveliness().lease_duration = Duration_t(kLivelinessLeaseSeconds);
    qos.liveliness().announcement_period = Duration_t(kLivelinessLeaseSeconds / 3);
  }
}

}  // namespace

fdds::TopicQos topic_qos(TopicKind kind) {
  fdds::TopicQos qos = fdds::TOPIC_QOS_DEFAULT;
  apply(policies(kind), qos);
  return qos;
}

fdds::DataWriterQos writer_qos(TopicKind kind) {
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  const auto p = policies(kind);
  apply(p, qos);
  if (p.reliability == fdds::RELIABLE_RELIABILITY_QOS) {
    qos.reliability().max_blocking_time = Duration_t(0.02);  // per attempt: Writer::write waits kMaxBlockingSeconds
    // Acknowledgements answer heartbeats: with the default 3 s period a full keep-all writer learns that
    // its readers have caught up only seconds later.
    qos.reliable_writer_qos().times.heartbeatPeriod = Duration_t(0.05);
  }
  // Synchronous publication: large samples (MB weights, snapshot chunks) are fragmented in write(), and a
  // failed write is reported to the caller instead of being lost in a background thread.
  qos.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  // Samples grow (sequences): let the history reallocate rather than preallocate the largest sample.
  qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  return qos;
}

fdds::DataReaderQos reader_qos(TopicKind kind) {
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  apply(policies(kind), qos);
  qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  return qos;
}

}  // namespace hjarl::dds
