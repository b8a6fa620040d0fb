// The shipped Fast DDS profiles load and carry data, and participants that know only a discovery server find
// each other through it. (Each test runs in its own process under ctest: loaded profiles are process-wide.)
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "../support/test_domain.hpp"
#include "hjarl/dds/endpoint.hpp"
#include "hjarl/dds/message_types.hpp"

namespace hjarl::dds {
namespace {

using namespace std::chrono_literals;

std::string profile(const char* name) { return std::string(HJARL_SOURCE_DIR) + "/deploy/profiles/" + name; }

ParticipantOptions with_profile(const char* file, const char* name) {
  ParticipantOptions o;
  o.domain_id = testing::exclusive_test_domain();
  o.name = name;
  o.profiles_file = file ? profile(file) : "";
  return o;
}

// A 4 MiB sample between two participants of the profile.
void expect_large_sample_delivered(const char* file) {
  Participant a(with_profile(file, "a")), b(with_profile(file, "b"));
  Reader<msg::PolicyWeights> reader(b, "t/large", TopicKind::weights);
  Writer<msg::PolicyWeights> writer(a, "t/large", TopicKind::weights);
  msg::PolicyWeights w;
  w.parameters(std::vector<std::uint8_t>(4 << 20, 0));
  for (std::size_t i = 0; i < w.parameters().size(); i += 4096) w.parameters()[i] = static_cast<std::uint8_t>(i >> 12);
  w.policy_version(42);
  ASSERT_TRUE(writer.write(w));
  msg::PolicyWeights got;
  ASSERT_TRUE(reader.take(got, 10s));
  EXPECT_EQ(got.policy_version(), 42u);
  EXPECT_EQ(got.parameters(), w.parameters());
}

TEST(Profiles, DefaultLoadsAndDelivers) { expect_large_sample_delivered("default.xml"); }
TEST(Profiles, LargeDataLoadsAndDelivers) { expect_large_sample_delivered("large_data.xml"); }

TEST(Profiles, MissingOrBrokenProfileIsNamed) {
  try {
    Participant p(with_profile("no_such.xml", "x"));
    FAIL() << "a missing profile was accepted";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such.xml"), std::string::npos) << e.what();
  }
  const auto broken = std::filesystem::temp_directory_path() / ("hjarl_broken_" + std::to_string(getpid()) + ".xml");
  { std::ofstream(broken) << "<dds><profiles><participant profile_name='x'>"; }
  ParticipantOptions o = with_profile(nullptr, "x");
  o.profiles_file = broken.string();
  EXPECT_THROW(Participant p(o), DdsError);
  std::filesystem::remove(broken);
}

// Two participants with multicast discovery off (ROS_DISCOVERY_SERVER turns them into clients) meet through a
// `fastdds discovery` server, as machines of a cluster without multicast do.
TEST(Profiles, DiscoveryServerConnectsItsClients) {
  if (std::system("command -v fast-discovery-server >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "fast-discovery-server (fastdds-tools) not installed";
  const int port = 20000 + testing::exclusive_test_domain() * 10;
  ::setenv("ROS_DISCOVERY_SERVER", ("127.0.0.1:" + std::to_string(port)).c_str(), 1);
  Participant a(with_profile(nullptr, "a")), b(with_profile(nullptr, "b"));
  ::unsetenv("ROS_DISCOVERY_SERVER");
  Writer<msg::Heartbeat> writer(a, "t/via_server", TopicKind::status);
  Reader<msg::Heartbeat> reader(b, "t/via_server", TopicKind::status);
  // No server yet: clients do not discover each other by multicast.
  EXPECT_FALSE(reader.wait_for_writers(1, 1500ms)) << "the clients met without the server";
  const pid_t server = fork();
  ASSERT_GE(server, 0);
  if (server == 0) {
    const std::string p = std::to_string(port);
    execlp("fast-discovery-server", "fast-discovery-server", "-i", "0", "-l", "127.0.0.1", "-p", p.c_str(),
           static_cast<char*>(nullptr));
    _exit(127);
  }
  msg::Heartbeat h;
  h.sequence_number(5);
  ASSERT_TRUE(writer.write(h));
  msg::Heartbeat got;
  EXPECT_TRUE(reader.take(got, 15s)) << "no sample through the discovery server";
  EXPECT_EQ(got.sequence_number(), 5u);
  kill(server, SIGTERM);
  waitpid(server, nullptr, 0);
}

}  // namespace
}  // namespace hjarl::dds
