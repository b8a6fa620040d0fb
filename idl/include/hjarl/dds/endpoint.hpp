#pragma once
// Typed writer and reader over one topic, with the QoS of its kind (qos.hpp) and loud events
// (endpoint_events.hpp). A Reader either hands every sample to a callback (on a Fast DDS thread: keep it
// short, never block in it) or is polled with take(timeout) from the caller's thread.
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/WriteParams.h>

#include "hjarl/dds/endpoint_events.hpp"
#include "hjarl/dds/participant.hpp"

namespace hjarl::dds {

using Clock = std::chrono::steady_clock;
using eprosima::fastdds::dds::SampleInfo;
using eprosima::fastrtps::rtps::GUID_t;
using eprosima::fastrtps::rtps::SampleIdentity;
using eprosima::fastrtps::rtps::WriteParams;

inline eprosima::fastrtps::Duration_t to_dds_duration(Clock::duration d) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(d).count();
  if (ns <= 0) return eprosima::fastrtps::Duration_t(0, 0);
  return eprosima::fastrtps::Duration_t(static_cast<int32_t>(ns / 1000000000), static_cast<uint32_t>(ns % 1000000000));
}

// Polls `done` until it holds or the timeout passes (discovery events have no waitable handle here).
template <class Predicate>
bool wait_until(Predicate done, Clock::duration timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

template <class T>
class Writer {
 public:
  Writer(Participant& participant, const std::string& topic_name, TopicKind kind)
      : participant_(participant), events_(topic_name) {
    auto& topic = participant.topic<T>(topic_name, kind);
    writer_ = participant.publisher().create_datawriter(&topic, writer_qos(kind), &events_,
                                                        eprosima::fastdds::dds::StatusMask::all());
    if (!writer_) throw DdsError("cannot create a writer on " + topic_name + " (QoS of kind " +
                                 std::string(to_string(kind)) + ")");
  }
  ~Writer() { participant_.publisher().delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // False when the sample could not be queued because a reliable keep-all writer stayed full for
  // kMaxBlockingSeconds: that sample will never be delivered. Fast DDS 2.9's own wait for room gives up early
  // (write() fails while the readers' acknowledgements are on their way), so the wait is done here.
  bool write(const T& sample) {
    WriteParams params;
    return write(sample, params);
  }
  // On return params.sample_identity() is the written sample's identity (what replies to it refer to).
  bool write(const T& sample, WriteParams& params) {
    return write_within(sample, params, std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(kMaxBlockingSeconds)));
  }
  // As write(), waiting up to `timeout` for room.
  bool write_within(const T& sample, WriteParams& params, Clock::duration timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      if (writer_->write(const_cast<T*>(&sample), params)) return true;
      if (Clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }

  int matched() const { return events_.counters().matched; }
  bool wait_for_readers(int count, Clock::duration timeout) const {
    return wait_until([&] { return matched() >= count; }, timeout);
  }
  const EndpointCounters& counters() const { return events_.counters(); }
  bool has_reader_of(const eprosima::fastrtps::rtps::GuidPrefix_t& participant) const {
    return events_.has_reader_of(participant);
  }
  const GUID_t& guid() const { return writer_->guid(); }
  eprosima::fastdds::dds::DataWriter& get() { return *writer_; }

 private:
  Participant& participant_;
  WriterEvents events_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

template <class T>
class Reader {
 public:
  // The sample may be moved or swapped from (the reader reuses the object for the next one).
  using Callback = std::function<void(T&, const SampleInfo&)>;

  // Without a callback the reader is polled with take().
  Reader(Participant& participant, const std::string& topic_name, TopicKind kind, Callback on_sample = {})
      : participant_(participant),
        on_sample_(std::move(on_sample)),
        events_(topic_name, on_sample_ ? std::function<void(eprosima::fastdds::dds::DataReader*)>(
                                             [this](eprosima::fastdds::dds::DataReader* r) { drain(r); })
                                       : nullptr) {
    auto& topic = participant.topic<T>(topic_name, kind);
    reader_ = participant.subscriber().create_datareader(&topic, reader_qos(kind), &events_,
                                                         eprosima::fastdds::dds::StatusMask::all());
    if (!reader_) throw DdsError("cannot create a reader on " + topic_name + " (QoS of kind " +
                                 std::string(to_string(kind)) + ")");
  }
  ~Reader() {
    reader_->set_listener(nullptr);
    participant_.subscriber().delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // Takes the next valid sample, waiting up to `timeout` for one; false on timeout.
  bool take(T& sample, SampleInfo& info, Clock::duration timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      while (reader_->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data) return true;
      const auto left = deadline - Clock::now();
      if (left <= Clock::duration::zero()) return false;
      reader_->wait_for_unread_message(to_dds_duration(left));
    }
  }
  bool take(T& sample, Clock::duration timeout) {
    SampleInfo info;
    return take(sample, info, timeout);
  }

  int matched() const { return events_.counters().matched; }
  bool wait_for_writers(int count, Clock::duration timeout) const {
    return wait_until([&] { return matched() >= count; }, timeout);
  }
  const EndpointCounters& counters() const { return events_.counters(); }
  const GUID_t& guid() const { return reader_->guid(); }
  eprosima::fastdds::dds::DataReader& get() { return *reader_; }

 private:
  void drain(eprosima::fastdds::dds::DataReader* r) {
    SampleInfo info;
    while (r->take_next_sample(&scratch_, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) on_sample_(scratch_, info);
  }

  Participant& participant_;
  Callback on_sample_;
  ReaderEvents events_;
  T scratch_{};
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace hjarl::dds
