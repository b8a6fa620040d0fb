#pragma once
// Listeners that make DDS's quiet events loud: matches, incompatible QoS, liveliness changes and lost or
// rejected samples are logged (spdlog) and counted, never silent. Readers may also forward data to a callback.
#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <set>
#include <string>

#include <fastdds/rtps/common/Guid.h>

#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>

namespace hjarl::dds {

struct EndpointCounters {
  std::atomic<int> matched{0};
  std::atomic<int> incompatible_qos{0};
  std::atomic<int> liveliness_lost{0};  // peers (writers, for a reader) whose liveliness lapsed
  std::atomic<int> samples_lost{0};
  std::atomic<int> samples_rejected{0};
};

class WriterEvents final : public eprosima::fastdds::dds::DataWriterListener {
 public:
  explicit WriterEvents(std::string topic) : topic_(std::move(topic)) {}
  const EndpointCounters& counters() const { return counters_; }
  // Whether a reader of the participant with this GUID prefix is matched (DataWriter::get_matched_subscriptions
  // is not implemented in Fast DDS 2.9, so the listener keeps the set).
  bool has_reader_of(const eprosima::fastrtps::rtps::GuidPrefix_t& participant) const;

  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& status) override;
  void on_offered_incompatible_qos(eprosima::fastdds::dds::DataWriter*,
                                   const eprosima::fastdds::dds::OfferedIncompatibleQosStatus& status) override;
  void on_liveliness_lost(eprosima::fastdds::dds::DataWriter*,
                          const eprosima::fastdds::dds::LivelinessLostStatus& status) override;

 private:
  std::string topic_;
  EndpointCounters counters_;
  mutable std::mutex mutex_;
  std::multiset<eprosima::fastrtps::rtps::GuidPrefix_t> reader_participants_;
};

class ReaderEvents final : public eprosima::fastdds::dds::DataReaderListener {
 public:
  ReaderEvents(std::string topic, std::function<void(eprosima::fastdds::dds::DataReader*)> on_data)
      : topic_(std::move(topic)), on_data_(std::move(on_data)) {}
  const EndpointCounters& counters() const { return counters_; }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override;
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override;
  void on_requested_incompatible_qos(eprosima::fastdds::dds::DataReader*,
                                     const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& status) override;
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& status) override;
  void on_sample_lost(eprosima::fastdds::dds::DataReader*, const eprosima::fastdds::dds::SampleLostStatus& status) override;
  void on_sample_rejected(eprosima::fastdds::dds::DataReader*,
                          const eprosima::fastdds::dds::SampleRejectedStatus& status) override;

 private:
  std::string topic_;
  bool time_to_report();

  std::function<void(eprosima::fastdds::dds::DataReader*)> on_data_;
  EndpointCounters counters_;
  std::chrono::steady_clock::time_point last_report_{};
};

// Name of a QoS policy id (for the incompatible-QoS messages).
std::string qos_policy_name(eprosima::fastdds::dds::QosPolicyId_t id);

}  // namespace hjarl::dds
