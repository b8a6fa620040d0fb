// The typed DDS layer between participants of one process: QoS semantics the components rely on (late
// joiners get transient-local samples, volatile topics do not replay), request/reply correlation, and loud
// incompatible-QoS events.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "hjarl/dds/endpoint.hpp"
#include "hjarl/dds/message_types.hpp"
#include "hjarl/dds/request_reply.hpp"
#include "../support/test_domain.hpp"

namespace hjarl::dds {
namespace {

using namespace std::chrono_literals;

// A domain of this test process alone, so suites running side by side never hear each other.
ParticipantOptions isolated(const char* name, Transport transport = Transport::automatic) {
  ParticipantOptions o;
  o.domain_id = testing::exclusive_test_domain();
  o.name = name;
  o.transport = transport;
  return o;
}

msg::Heartbeat heartbeat(std::uint64_t n) {
  msg::Heartbeat h;
  h.schema_version(msg::SCHEMA_VERSION);
  h.sender_id("test");
  h.role("test");
  h.sequence_number(n);
  return h;
}

TEST(DdsLayer, TransientLocalReachesLateJoinerVolatileDoesNot) {
  Participant a(isolated("a")), b(isolated("b"));
  Writer<msg::Heartbeat> latched(a, "t/latched", TopicKind::status);
  Writer<msg::Heartbeat> plain(a, "t/plain", TopicKind::request);
  ASSERT_TRUE(latched.write(heartbeat(7)));
  ASSERT_TRUE(plain.write(heartbeat(8)));
  Reader<msg::Heartbeat> late_latched(b, "t/latched", TopicKind::status);
  Reader<msg::Heartbeat> late_plain(b, "t/plain", TopicKind::request);
  msg::Heartbeat got;
  ASSERT_TRUE(late_latched.take(got, 5s));
  EXPECT_EQ(got.sequence_number(), 7u);
  ASSERT_TRUE(late_plain.wait_for_writers(1, 5s));
  EXPECT_FALSE(late_plain.take(got, 300ms)) << "a volatile topic replayed a sample written before the reader existed";
  ASSERT_TRUE(plain.wait_for_readers(1, 5s));
  ASSERT_TRUE(plain.write(heartbeat(9)));
  ASSERT_TRUE(late_plain.take(got, 5s));
  EXPECT_EQ(got.sequence_number(), 9u);
}

TEST(DdsLayer, CallbackReaderSeesEverySampleInOrder) {
  Participant a(isolated("a")), b(isolated("b"));
  std::atomic<int> seen{0}, out_of_order{0};
  Reader<msg::Heartbeat> reader(b, "t/stream", TopicKind::experience, [&](const msg::Heartbeat& h, const SampleInfo&) {
    if (h.sequence_number() != static_cast<std::uint64_t>(seen)) ++out_of_order;
    ++seen;
  });
  Writer<msg::Heartbeat> writer(a, "t/stream", TopicKind::experience);
  ASSERT_TRUE(writer.wait_for_readers(1, 5s));
  for (int i = 0; i < 500; ++i) {
    const auto t0 = Clock::now();
    const bool ok = writer.write(heartbeat(i));
    ASSERT_TRUE(ok) << i << " seen " << seen << " after " << std::chrono::duration<double>(Clock::now() - t0).count();
  }
  ASSERT_TRUE(wait_until([&] { return seen == 500; }, 10s)) << seen;
  EXPECT_EQ(out_of_order, 0);
}

TEST(DdsLayer, FullKeepAllWriterFailsAfterItsBlockingTime) {
  Participant a(isolated("a")), b(isolated("b"));
  Reader<msg::Heartbeat> stalled(b, "t/stalled", TopicKind::experience);  // never taken from
  Writer<msg::Heartbeat> writer(a, "t/stalled", TopicKind::experience);
  ASSERT_TRUE(writer.wait_for_readers(1, 5s));
  int written = 0;
  auto failed_after = Clock::duration::zero();
  for (int i = 0; i < 1000; ++i) {
    const auto t0 = Clock::now();
    if (!writer.write(heartbeat(i))) {
      failed_after = Clock::now() - t0;
      break;
    }
    ++written;
  }
  // The reader holds 64, the writer 64 more; then write() must fail, and only after blocking for its limit.
  EXPECT_GE(written, 64);
  EXPECT_LE(written, 200);
  EXPECT_GE(failed_after, std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(kMaxBlockingSeconds * 0.9)));
}

TEST(DdsLayer, RepliesReachOnlyTheirRequester) {
  Participant service(isolated("service")), c1(isolated("c1")), c2(isolated("c2"));
  Replier<msg::ValueQueryRequest, msg::ValueQueryReply> replier(service, "t/echo");
  Requester<msg::ValueQueryRequest, msg::ValueQueryReply> r1(c1, "t/echo"), r2(c2, "t/echo");
  std::atomic<bool> stop{false};
  std::thread server([&] {
    msg::ValueQueryRequest req;
    SampleIdentity id;
    while (!stop)
      if (replier.take_request(req, id, 50ms)) {
        msg::ValueQueryReply rep;
        rep.request_id(req.request_id());
        rep.error(req.sender_id());
        replier.reply(id, rep);
      }
  });
  ASSERT_TRUE(r1.wait_for_service(5s));
  ASSERT_TRUE(r2.wait_for_service(5s));
  for (std::uint64_t k = 0; k < 20; ++k) {
    msg::ValueQueryRequest q1, q2;
    q1.request_id(2 * k);
    q1.sender_id("c1");
    q2.request_id(2 * k + 1);
    q2.sender_id("c2");
    const auto id1 = r1.send(q1), id2 = r2.send(q2);
    ASSERT_TRUE(id1 && id2);
    msg::ValueQueryReply a1, a2;
    ASSERT_TRUE(r2.receive(*id2, a2, 5s));
    ASSERT_TRUE(r1.receive(*id1, a1, 5s));
    EXPECT_EQ(a1.request_id(), 2 * k);
    EXPECT_EQ(a1.error(), "c1");
    EXPECT_EQ(a2.request_id(), 2 * k + 1);
    EXPECT_EQ(a2.error(), "c2");
  }
  stop = true;
  server.join();
}

// Every requester's reader sees every reply; one that never asks must not fill up and stall the replier
// (a reliable keep-all reader that is not drained blocks its writer for everyone).
TEST(DdsLayer, IdleRequesterDoesNotStallTheOthers) {
  Participant service(isolated("service")), busy(isolated("busy")), idle(isolated("idle"));
  Replier<msg::ValueQueryRequest, msg::ValueQueryReply> replier(service, "t/idle");
  Requester<msg::ValueQueryRequest, msg::ValueQueryReply> active(busy, "t/idle"), silent(idle, "t/idle");
  std::atomic<bool> stop{false};
  std::thread server([&] {
    msg::ValueQueryRequest req;
    msg::ValueQueryReply rep;
    SampleIdentity id;
    while (!stop)
      if (replier.take_request(req, id, 50ms)) {
        rep.request_id(req.request_id());
        replier.reply(id, rep);
      }
  });
  ASSERT_TRUE(active.wait_for_service(5s));
  ASSERT_TRUE(silent.wait_for_service(5s));
  int answered = 0;
  for (std::uint64_t k = 0; k < 1000; ++k) {  // well past the reply queue's 256 samples
    msg::ValueQueryRequest q;
    q.request_id(k);
    msg::ValueQueryReply rep;
    if (!active.call(q, rep, 3s)) break;
    answered += rep.request_id() == k;
  }
  stop = true;
  server.join();
  EXPECT_EQ(answered, 1000);
}

TEST(DdsLayer, RequestWithoutServiceTimesOut) {
  Participant c(isolated("lonely"));
  Requester<msg::ValueQueryRequest, msg::ValueQueryReply> r(c, "t/nobody");
  EXPECT_FALSE(r.wait_for_service(200ms));
  msg::ValueQueryReply rep;
  const auto start = Clock::now();
  EXPECT_FALSE(r.call(msg::ValueQueryRequest{}, rep, 300ms));
  EXPECT_LT(Clock::now() - start, 2s);
}

TEST(DdsLayer, IncompatibleQosIsCountedOnBothSides) {
  Participant a(isolated("a")), b(isolated("b"));
  // A best-effort sensor writer cannot serve a reader that insists on reliability.
  Writer<geometry_msgs::msg::Twist> writer(a, "t/mismatch", TopicKind::ros2_sensor);
  Reader<geometry_msgs::msg::Twist> reader(b, "t/mismatch", TopicKind::ros2_default);
  EXPECT_TRUE(wait_until([&] { return reader.counters().incompatible_qos > 0 && writer.counters().incompatible_qos > 0; }, 5s));
  EXPECT_EQ(reader.matched(), 0);
}

TEST(DdsLayer, UdpOnlyTransportDelivers) {
  Participant a(isolated("a", Transport::udp)), b(isolated("b", Transport::udp));
  Writer<msg::Heartbeat> writer(a, "t/udp", TopicKind::status);
  Reader<msg::Heartbeat> reader(b, "t/udp", TopicKind::status);
  ASSERT_TRUE(writer.write(heartbeat(3)));
  msg::Heartbeat got;
  ASSERT_TRUE(reader.take(got, 5s));
  EXPECT_EQ(got.sequence_number(), 3u);
}

TEST(DdsLayer, BadTransportAndDomainAreNamed) {
  EXPECT_THROW(transport_from_string("tcp"), std::invalid_argument);
  ParticipantOptions o;
  o.domain_id = 400;
  EXPECT_THROW(Participant p(o), DdsError);
  ::setenv("HJARL_DOMAIN_ID", "seven", 1);
  EXPECT_THROW(domain_id_from_environment(), std::invalid_argument);
  ::unsetenv("HJARL_DOMAIN_ID");
  EXPECT_EQ(domain_id_from_environment(), 0);
}

}  // namespace
}  // namespace hjarl::dds
