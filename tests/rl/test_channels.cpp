// The in-process channels: FIFO order, bounded blocking with timeouts, latest-wins weights, close() waking
// waiters, and the batch shape check the learner relies on.
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "hjarl/rl/channels.hpp"

namespace hjarl::rl {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

ExperienceBatchData batch_with_sequence(std::uint64_t seq) {
  ExperienceBatchData b;
  b.sender_id = "worker/0";
  b.batch_sequence = seq;
  return b;
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

TEST(ExperienceQueue, DeliversInSendOrder) {
  InProcessExperienceQueue q(8);
  for (std::uint64_t i = 0; i < 5; ++i) ASSERT_TRUE(q.send(batch_with_sequence(i), 0ms));
  for (std::uint64_t i = 0; i < 5; ++i) {
    const auto b = q.receive(0ms);
    ASSERT_TRUE(b.has_value());
    EXPECT_EQ(b->batch_sequence, i);
  }
  EXPECT_FALSE(q.receive(0ms).has_value());
}

TEST(ExperienceQueue, SendBlocksWhileFullAndGivesUpAfterItsTimeout) {
  InProcessExperienceQueue q(2);
  ASSERT_TRUE(q.send(batch_with_sequence(0), 0ms));
  ASSERT_TRUE(q.send(batch_with_sequence(1), 0ms));
  const auto t0 = Clock::now();
  EXPECT_FALSE(q.send(batch_with_sequence(2), 50ms));  // full: refused after the timeout
  EXPECT_GE(seconds_since(t0), 0.045);
  EXPECT_EQ(q.size(), 2u);
}

TEST(ExperienceQueue, ABlockedSendProceedsWhenTheLearnerReceives) {
  InProcessExperienceQueue q(1);
  ASSERT_TRUE(q.send(batch_with_sequence(0), 0ms));
  std::thread consumer([&] {
    std::this_thread::sleep_for(30ms);
    EXPECT_EQ(q.receive(1s)->batch_sequence, 0u);
  });
  const auto t0 = Clock::now();
  EXPECT_TRUE(q.send(batch_with_sequence(1), 5s));
  EXPECT_GE(seconds_since(t0), 0.025);
  EXPECT_LT(seconds_since(t0), 4.0);
  consumer.join();
  EXPECT_EQ(q.receive(0ms)->batch_sequence, 1u);
}

TEST(ExperienceQueue, ReceiveWaitsForItsTimeoutThenReturnsNothing) {
  InProcessExperienceQueue q(1);
  const auto t0 = Clock::now();
  EXPECT_FALSE(q.receive(40ms).has_value());
  EXPECT_GE(seconds_since(t0), 0.035);
}

TEST(ExperienceQueue, CloseWakesWaitersAndDrainsWhatIsQueued) {
  InProcessExperienceQueue q(1);
  std::thread receiver([&] { EXPECT_FALSE(q.receive(10s).has_value()); });
  std::this_thread::sleep_for(20ms);
  const auto t0 = Clock::now();
  q.close();
  receiver.join();
  EXPECT_LT(seconds_since(t0), 1.0);
  EXPECT_FALSE(q.send(batch_with_sequence(0), 0ms));  // refused once closed

  InProcessExperienceQueue r(2);
  ASSERT_TRUE(r.send(batch_with_sequence(7), 0ms));
  r.close();
  EXPECT_EQ(r.receive(0ms)->batch_sequence, 7u);  // queued before close: still delivered
  EXPECT_FALSE(r.receive(0ms).has_value());
}

TEST(ExperienceQueue, ZeroCapacityIsRefused) { EXPECT_THROW(InProcessExperienceQueue(0), std::invalid_argument); }

PolicyWeightsMessage weights(std::uint64_t version, std::string role = std::string(kProtagonistRole)) {
  PolicyWeightsMessage w;
  w.policy_version = version;
  w.role = std::move(role);
  w.parameters = nn::Bytes(16, static_cast<std::uint8_t>(version));
  return w;
}

TEST(Weights, LatestWinsPerRole) {
  InProcessWeights channel;
  PolicyWeightsMessage out;
  EXPECT_FALSE(channel.wait_newer(kProtagonistRole, -1, 0ms, out));  // nothing published
  channel.publish(weights(1));
  channel.publish(weights(2));
  channel.publish(weights(5, adversary_role(0)));
  ASSERT_TRUE(channel.wait_newer(kProtagonistRole, -1, 0ms, out));
  EXPECT_EQ(out.policy_version, 2u);  // the older version was replaced, never queued
  EXPECT_EQ(out.parameters, nn::Bytes(16, 2));
  channel.publish(weights(1));  // an older version never replaces a newer one
  EXPECT_EQ(channel.latest_version(kProtagonistRole), 2);
  EXPECT_FALSE(channel.wait_newer(kProtagonistRole, 2, 10ms, out));  // nothing newer than 2
  ASSERT_TRUE(channel.wait_newer("adversary/0", -1, 0ms, out));
  EXPECT_EQ(out.policy_version, 5u);
  EXPECT_EQ(out.role, "adversary/0");
  EXPECT_EQ(channel.latest_version("adversary/1"), -1);
}

TEST(Weights, WaitNewerWakesOnPublishAndOnClose) {
  InProcessWeights channel;
  channel.publish(weights(3));
  std::thread publisher([&] {
    std::this_thread::sleep_for(20ms);
    channel.publish(weights(4));
  });
  PolicyWeightsMessage out;
  const auto t0 = Clock::now();
  ASSERT_TRUE(channel.wait_newer(kProtagonistRole, 3, 5s, out));
  EXPECT_EQ(out.policy_version, 4u);
  EXPECT_LT(seconds_since(t0), 4.0);
  publisher.join();

  std::thread closer([&] {
    std::this_thread::sleep_for(20ms);
    channel.close();
  });
  EXPECT_FALSE(channel.wait_newer(kProtagonistRole, 4, 10s, out));
  closer.join();
}

TEST(Weights, ReceivingIntoASizedMessageKeepsItsBuffer) {
  InProcessWeights channel;
  PolicyWeightsMessage out = weights(0);
  const std::uint8_t* storage = out.parameters.data();
  channel.publish(weights(1));
  ASSERT_TRUE(channel.wait_newer(kProtagonistRole, 0, 0ms, out));
  EXPECT_EQ(out.parameters.data(), storage);  // copied into the existing buffer: no allocation on a worker
}

ExperienceBatchData well_formed(std::uint32_t envs, std::uint32_t steps) {
  ExperienceBatchData b;
  b.env_count = envs;
  b.steps = steps;
  b.observation_dim = 3;
  b.action_dim = 1;
  const std::size_t n = b.num_samples();
  b.observations.resize(n * 3);
  b.actions.resize(n);
  b.log_probs.resize(n);
  b.rewards.resize(n);
  b.values.resize(n);
  b.terminated.assign(n, 0);
  b.truncated.assign(n, 0);
  b.last_observations.resize(envs * 3);
  return b;
}

TEST(ExperienceBatch, ShapeCheckNamesTheFieldAndTheExpectedSize) {
  EXPECT_EQ(well_formed(2, 4).check_shape(), "");
  auto b = well_formed(2, 4);
  b.log_probs.pop_back();
  EXPECT_EQ(b.check_shape(), "log_probs has 7 entries, expected 8 (env_count 2 x steps 4)");
  b = well_formed(2, 4);
  b.truncated[3] = 1;  // one truncation needs one bootstrap observation
  EXPECT_NE(b.check_shape().find("bootstrap_observations has 0 entries, expected 3"), std::string::npos);
  b.bootstrap_observations.resize(3);
  EXPECT_EQ(b.check_shape(), "");
  b.terminated[3] = 1;
  EXPECT_NE(b.check_shape().find("both terminated and truncated"), std::string::npos);
  b = well_formed(2, 4);
  b.terminated[0] = 2;
  EXPECT_NE(b.check_shape().find("neither 0 nor 1"), std::string::npos);
  EXPECT_NE(well_formed(0, 4).check_shape().find("empty"), std::string::npos);
}

}  // namespace
}  // namespace hjarl::rl
