#include "hjarl/dds/endpoint_events.hpp"

#include <fastdds/dds/core/policy/QosPolicies.hpp>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <spdlog/spdlog.h>

namespace hjarl::dds {

namespace fdds = eprosima::fastdds::dds;

std::string qos_policy_name(fdds::QosPolicyId_t id) {
  switch (id) {
    case fdds::RELIABILITY_QOS_POLICY_ID: return "reliability";
    case fdds::DURABILITY_QOS_POLICY_ID: return "durability";
    case fdds::HISTORY_QOS_POLICY_ID: return "history";
    case fdds::LIVELINESS_QOS_POLICY_ID: return "liveliness";
    case fdds::DEADLINE_QOS_POLICY_ID: return "deadline";
    case fdds::OWNERSHIP_QOS_POLICY_ID: return "ownership";
    case fdds::RESOURCELIMITS_QOS_POLICY_ID: return "resource limits";
    case fdds::DATAREPRESENTATION_QOS_POLICY_ID: return "data representation";
    case fdds::PARTITION_QOS_POLICY_ID: return "partition";
    default: return "policy " + std::to_string(static_cast<int>(id));
  }
}

bool WriterEvents::has_reader_of(const eprosima::fastrtps::rtps::GuidPrefix_t& participant) const {
  std::lock_guard lock(mutex_);
  return reader_participants_.count(participant) > 0;
}

void WriterEvents::on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& status) {
  {
    std::lock_guard lock(mutex_);
    const auto prefix = eprosima::fastrtps::rtps::iHandle2GUID(status.last_subscription_handle).guidPrefix;
    if (status.current_count_change > 0) reader_participants_.insert(prefix);
    if (status.current_count_change < 0)
      if (auto it = reader_participants_.find(prefix); it != reader_participants_.end()) reader_participants_.erase(it);
  }
  counters_.matched = status.current_count;
  spdlog::debug("dds: writer on {}: {} reader(s) matched", topic_, status.current_count);
}

void WriterEvents::on_offered_incompatible_qos(fdds::DataWriter*, const fdds::OfferedIncompatibleQosStatus& status) {
  ++counters_.incompatible_qos;
  spdlog::warn("dds: a reader of {} requests QoS this writer does not offer ({}); they will not communicate", topic_,
               qos_policy_name(status.last_policy_id));
}

void WriterEvents::on_liveliness_lost(fdds::DataWriter*, const fdds::LivelinessLostStatus&) {
  ++counters_.liveliness_lost;
  spdlog::warn("dds: writer on {} missed its liveliness lease (process stalled?)", topic_);
}

void ReaderEvents::on_data_available(fdds::DataReader* reader) {
  if (on_data_) on_data_(reader);
}

void ReaderEvents::on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& status) {
  counters_.matched = status.current_count;
  spdlog::debug("dds: reader on {}: {} writer(s) matched", topic_, status.current_count);
}

void ReaderEvents::on_requested_incompatible_qos(fdds::DataReader*, const fdds::RequestedIncompatibleQosStatus& status) {
  ++counters_.incompatible_qos;
  spdlog::warn("dds: a writer of {} offers QoS this reader cannot accept ({}); they will not communicate", topic_,
               qos_policy_name(status.last_policy_id));
}

void ReaderEvents::on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& status) {
  if (status.not_alive_count_change > 0) {
    counters_.liveliness_lost += status.not_alive_count_change;
    spdlog::warn("dds: a writer of {} lost its liveliness ({} alive, {} not alive)", topic_, status.alive_count,
                 status.not_alive_count);
  } else if (status.alive_count_change > 0) {
    spdlog::debug("dds: a writer of {} is alive ({} alive)", topic_, status.alive_count);
  }
}

// Losses and rejections come in bursts of thousands: one line per second per endpoint says enough.
bool ReaderEvents::time_to_report() {
  const auto now = std::chrono::steady_clock::now();
  if (now - last_report_ < std::chrono::seconds(1)) return false;
  last_report_ = now;
  return true;
}

void ReaderEvents::on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& status) {
  counters_.samples_lost += status.total_count_change;
  if (time_to_report()) spdlog::warn("dds: sample(s) lost on {} ({} in all)", topic_, status.total_count);
}

void ReaderEvents::on_sample_rejected(fdds::DataReader*, const fdds::SampleRejectedStatus& status) {
  counters_.samples_rejected += status.total_count_change;
  if (time_to_report())
    spdlog::warn("dds: sample(s) rejected on {}: the reader's queue is full ({} in all)", topic_, status.total_count);
}

}  // namespace hjarl::dds
