// The project's wire types: ROS-2-style names, a hand-checked CDR layout for the heartbeat, and lossless
// round trips of the variable-size messages of the value-function service.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include <fastrtps/rtps/common/SerializedPayload.h>

#include "hjarl/msg/GridSnapshot.h"
#include "hjarl/msg/GridSnapshotPubSubTypes.h"
#include "hjarl/msg/Heartbeat.h"
#include "hjarl/msg/HeartbeatPubSubTypes.h"
#include "hjarl/msg/ValueFunctionCatalog.h"
#include "hjarl/msg/ValueFunctionCatalogPubSubTypes.h"
#include "hjarl/msg/ValueQuery.h"
#include "hjarl/msg/ValueQueryPubSubTypes.h"

namespace {

template <class PubSubType, class Message>
Message round_trip(Message& message, std::vector<unsigned char>* bytes = nullptr) {
  PubSubType type;
  const std::uint32_t size = type.getSerializedSizeProvider(&message)();
  eprosima::fastrtps::rtps::SerializedPayload_t payload(size);
  EXPECT_TRUE(type.serialize(&message, &payload));
  if (bytes) bytes->assign(payload.data, payload.data + payload.length);
  Message out;
  EXPECT_TRUE(type.deserialize(&payload, &out));
  return out;
}

TEST(ProjectTypes, NamesFollowTheRos2Mangling) {
  EXPECT_STREQ(hjarl::msg::HeartbeatPubSubType().getName(), "hjarl::msg::dds_::Heartbeat_");
  EXPECT_STREQ(hjarl::msg::ValueQueryRequestPubSubType().getName(), "hjarl::msg::dds_::ValueQueryRequest_");
  EXPECT_EQ(hjarl::msg::SCHEMA_VERSION, 1);
}

TEST(ProjectTypes, HeartbeatBytes) {
  hjarl::msg::Heartbeat hb;
  hb.schema_version(hjarl::msg::SCHEMA_VERSION);
  hb.sender_id("solver/h/7");
  hb.role("solver");
  hb.sequence_number(42);
  hb.unix_time_ns(-5);
  hb.state("ready");
  std::vector<unsigned char> bytes;
  const auto back = round_trip<hjarl::msg::HeartbeatPubSubType>(hb, &bytes);
  // Offsets after the CDR_LE header: uint16 at 0, 2 bytes of padding, "solver/h/7" (length 11 with its NUL)
  // at 4..18, 1 pad, "solver" (length 7) at 20..30, 1 pad, the uint64 at 32, the int64 at 40, "ready" at 48.
  std::vector<unsigned char> expected = {0x00, 0x01, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 11, 0, 0, 0};
  for (char c : std::string("solver/h/7")) expected.push_back(static_cast<unsigned char>(c));
  expected.push_back(0);                            // offset 19 (after the 4-byte header)
  expected.push_back(0);                            // pad to 20
  for (unsigned char c : {7, 0, 0, 0}) expected.push_back(c);
  for (char c : std::string("solver")) expected.push_back(static_cast<unsigned char>(c));
  expected.push_back(0);                            // offset 31
  expected.push_back(0);                            // pad to 32
  for (unsigned char c : {42, 0, 0, 0, 0, 0, 0, 0}) expected.push_back(c);
  for (unsigned char c : {0xfb, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff}) expected.push_back(c);  // -5
  for (unsigned char c : {6, 0, 0, 0}) expected.push_back(c);
  for (char c : std::string("ready")) expected.push_back(static_cast<unsigned char>(c));
  expected.push_back(0);
  EXPECT_EQ(bytes, expected);
  EXPECT_EQ(back.state(), "ready");
  EXPECT_EQ(back.unix_time_ns(), -5);
}

TEST(ProjectTypes, ValueQueryRoundTrip) {
  hjarl::msg::ValueQueryRequest req;
  req.schema_version(1);
  req.sender_id("worker/a/1");
  req.request_id(99);
  req.name("sig_1v1");
  req.state_dim(4);
  for (int i = 0; i < 4 * 1024; ++i) req.states().push_back(0.001 * i - 1.0);
  req.with_worst_disturbance(true);
  const auto r = round_trip<hjarl::msg::ValueQueryRequestPubSubType>(req);
  EXPECT_EQ(r.states(), req.states());
  EXPECT_EQ(r.name(), "sig_1v1");
  EXPECT_TRUE(r.with_worst_disturbance());
  EXPECT_FALSE(r.with_optimal_control());

  hjarl::msg::ValueQueryReply rep;
  rep.request_id(99);
  rep.status(3);
  rep.error("state 2 has 3 entries, the value function has 4 dimensions");
  rep.values({0.5f, -0.25f});
  rep.gradients({1, 2, 3, 4, 5, 6, 7, 8});
  rep.in_bounds({true, false});
  const auto b = round_trip<hjarl::msg::ValueQueryReplyPubSubType>(rep);
  EXPECT_EQ(b.error(), rep.error());
  EXPECT_EQ(b.values(), rep.values());
  EXPECT_EQ(b.gradients(), rep.gradients());
  EXPECT_EQ(b.in_bounds(), rep.in_bounds());
}

TEST(ProjectTypes, CatalogAndSnapshotRoundTrip) {
  hjarl::msg::ValueFunctionCatalog catalog;
  catalog.revision(3);
  hjarl::msg::ValueFunctionEntry entry;
  entry.name("dubins_1v0");
  entry.has_level(false);
  for (auto [lo, hi, n, periodic] : {std::tuple{-1.1, 1.1, 100u, false}, std::tuple{-3.14, 3.14, 200u, true}}) {
    hjarl::msg::GridAxis axis;
    axis.lo(lo);
    axis.hi(hi);
    axis.points(n);
    axis.periodic(periodic);
    entry.axes().push_back(axis);
  }
  entry.value_bytes(8000000);
  catalog.entries().push_back(entry);
  const auto c = round_trip<hjarl::msg::ValueFunctionCatalogPubSubType>(catalog);
  ASSERT_EQ(c.entries().size(), 1u);
  ASSERT_EQ(c.entries()[0].axes().size(), 2u);
  EXPECT_TRUE(c.entries()[0].axes()[1].periodic());
  EXPECT_EQ(c.entries()[0].axes()[1].points(), 200u);

  hjarl::msg::SnapshotChunk chunk;
  chunk.chunk_index(5);
  chunk.chunk_total(9);
  chunk.offset(5u << 20);
  chunk.data().resize(1 << 20);
  for (std::size_t i = 0; i < chunk.data().size(); ++i) chunk.data()[i] = static_cast<std::uint8_t>(i * 131u);
  const auto s = round_trip<hjarl::msg::SnapshotChunkPubSubType>(chunk);
  EXPECT_EQ(s.data(), chunk.data());
  EXPECT_EQ(s.offset(), 5u << 20);
}

}  // namespace
