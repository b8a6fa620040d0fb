#pragma once
// One DDS participant of a process (or of a component in the all-in-one process), with the publisher and
// subscriber its endpoints share and the topics they use. The participant QoS comes from the XML profiles
// Fast DDS finds (FASTRTPS_DEFAULT_PROFILES_FILE, DEFAULT_FASTRTPS_PROFILES.xml, or `profiles_file`), else
// from hjarl's defaults; a transport other than `automatic` always wins over both.
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "hjarl/dds/qos.hpp"

namespace hjarl::dds {

// Every failure to build a DDS entity (participant, topic, endpoint), with what was asked for.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Transport {
  automatic,  // Fast DDS's builtin transports: shared memory between processes of a host, UDP otherwise
  udp,        // UDPv4 only (also what secure participants must use: see DDS-SECURITY.md)
  shm,        // shared memory only (one host)
};
Transport transport_from_string(const std::string& name);  // throws std::invalid_argument naming the choices

struct ParticipantOptions {
  int domain_id = -1;          // -1: HJARL_DOMAIN_ID from the environment, else 0
  std::string name = "hjarl";  // participant name, shown by discovery tools
  Transport transport = Transport::automatic;
  std::string profiles_file;   // an extra Fast DDS XML file to load (its default participant profile applies)
  // Participant liveliness when no XML profile sets it: peers that crash are dropped after this lease.
  double lease_seconds = 3.0;
};

// Domain id from HJARL_DOMAIN_ID (0 when unset); throws std::invalid_argument when it is not 0..232.
int domain_id_from_environment();

// Maps a message type to its fastddsgen type support; specialised for every wire type in message_types.hpp.
template <class T>
struct TopicTypeOf;

class Participant {
 public:
  explicit Participant(ParticipantOptions options = {});
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant& get() { return *participant_; }
  eprosima::fastdds::dds::Publisher& publisher() { return *publisher_; }
  eprosima::fastdds::dds::Subscriber& subscriber() { return *subscriber_; }
  int domain_id() const { return domain_id_; }
  const std::string& name() const { return name_; }
  // "<name>/<host>/<pid>": the sender id every project message carries.
  const std::string& sender_id() const { return sender_id_; }

  // The topic `name` with T's type (registered on first use). Topics are shared by the endpoints that use them.
  template <class T>
  eprosima::fastdds::dds::Topic& topic(const std::string& name, TopicKind kind) {
    return topic(name, kind, [] { return eprosima::fastdds::dds::TypeSupport(new typename TopicTypeOf<T>::type()); });
  }

 private:
  eprosima::fastdds::dds::Topic& topic(const std::string& name, TopicKind kind,
                                       eprosima::fastdds::dds::TypeSupport (*make_type)());

  std::string name_;
  std::string sender_id_;
  int domain_id_ = 0;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace hjarl::dds
