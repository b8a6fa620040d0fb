#include "hjarl/dds/participant.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <spdlog/spdlog.h>

namespace hjarl::dds {

namespace fdds = eprosima::fastdds::dds;

Transport transport_from_string(const std::string& name) {
  if (name == "automatic" || name == "auto") return Transport::automatic;
  if (name == "udp") return Transport::udp;
  if (name == "shm") return Transport::shm;
  throw std::invalid_argument("transport '" + name + "': expected automatic, udp or shm");
}

int domain_id_from_environment() {
  const char* text = std::getenv("HJARL_DOMAIN_ID");
  if (!text || !*text) return 0;
  char* end = nullptr;
  const long id = std::strtol(text, &end, 10);
  if (*end != '\0' || id < 0 || id > 232)
    throw std::invalid_argument(std::string("HJARL_DOMAIN_ID=") + text + ": expected a domain id from 0 to 232");
  return static_cast<int>(id);
}

namespace {

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown-host";
  return buf;
}

// Whether Fast DDS will read an XML profile of the user's (then the participant QoS is theirs).
bool user_profile_present(const ParticipantOptions& options) {
  return !options.profiles_file.empty() || std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE") != nullptr ||
         std::filesystem::exists("DEFAULT_FASTRTPS_PROFILES.xml");
}

}  // namespace

Participant::Participant(ParticipantOptions options) : name_(options.name) {
  domain_id_ = options.domain_id >= 0 ? options.domain_id : domain_id_from_environment();
  if (domain_id_ > 232) throw DdsError("domain id " + std::to_string(domain_id_) + " is above 232");
  sender_id_ = name_ + "/" + host_name() + "/" + std::to_string(getpid());
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (!options.profiles_file.empty()) {
    if (!std::filesystem::exists(options.profiles_file))
      throw DdsError("Fast DDS profiles file " + options.profiles_file + " does not exist");
    if (factory->load_XML_profiles_file(options.profiles_file) != ReturnCode_t::RETCODE_OK)
      throw DdsError("Fast DDS profiles file " + options.profiles_file + " could not be loaded (see Fast DDS's log)");
  }
  factory->load_profiles();
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  qos.name(name_);
  if (!user_profile_present(options)) {
    qos.wire_protocol().builtin.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(options.lease_seconds);
    qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod =
        eprosima::fastrtps::Duration_t(options.lease_seconds / 4);
  }
  if (options.transport != Transport::automatic) {
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.clear();
    if (options.transport == Transport::udp) {
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      udp->sendBufferSize = udp->receiveBufferSize = 4 << 20;
      qos.transport().user_transports.push_back(udp);
    } else {
      auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
      shm->segment_size(8 << 20);
      qos.transport().user_transports.push_back(shm);
    }
  }
  participant_ = factory->create_participant(domain_id_, qos);
  if (!participant_)
    throw DdsError("cannot create a DDS participant on domain " + std::to_string(domain_id_) +
                   (user_profile_present(options) ? " (check the XML profile)" : ""));
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw DdsError("cannot create the publisher/subscriber of participant " + name_);
  }
  spdlog::debug("dds: participant {} on domain {}", sender_id_, domain_id_);
}

Participant::~Participant() {
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic& Participant::topic(const std::string& name, TopicKind kind, fdds::TypeSupport (*make_type)()) {
  std::lock_guard lock(mutex_);
  if (auto it = topics_.find(name); it != topics_.end()) return *it->second;
  fdds::TypeSupport type = make_type();
  const std::string type_name = type.get_type_name();
  if (participant_->register_type(type) != ReturnCode_t::RETCODE_OK &&
      participant_->find_type(type_name).empty())
    throw DdsError("cannot register type " + type_name);
  fdds::Topic* t = participant_->create_topic(name, type_name, topic_qos(kind));
  if (!t) throw DdsError("cannot create topic " + name + " of type " + type_name);
  topics_[name] = t;
  return *t;
}

}  // namespace hjarl::dds
