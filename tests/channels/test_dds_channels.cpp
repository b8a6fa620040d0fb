// The training channels over DDS keep the in-process channels' semantics (channels.hpp): latest-wins weights
// per role for late joiners, experience that arrives whole and in order, run and schema filtering.
#include <cmath>
#include <cstdlib>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/test_domain.hpp"
#include "hjarl/dds/endpoint.hpp"
#include "hjarl/rl/dds_channels.hpp"

namespace hjarl::rl {
namespace {

using namespace std::chrono_literals;

dds::ParticipantOptions isolated(const char* name) {
  dds::ParticipantOptions o;
  o.domain_id = testing::exclusive_test_domain();
  o.name = name;
  return o;
}

PolicyWeightsMessage weights(std::string role, std::uint64_t version, std::string run = "run-1") {
  PolicyWeightsMessage w;
  w.sender_id = "learner";
  w.run_id = std::move(run);
  w.role = std::move(role);
  w.policy_version = version;
  for (int i = 0; i < 1000; ++i) w.parameters.push_back(static_cast<std::uint8_t>(version * 7 + i));
  w.observation_normalizer = {1, 2, 3};
  return w;
}

ExperienceBatchData batch(std::uint64_t sequence) {
  ExperienceBatchData b;
  b.sender_id = "worker/1";
  b.run_id = "run-1";
  b.policy_version = 4;
  b.batch_sequence = sequence;
  b.env_count = 2;
  b.steps = 3;
  b.observation_dim = 4;
  b.action_dim = 2;
  for (int i = 0; i < 24; ++i) b.observations.push_back(0.5f * i + sequence);
  for (int i = 0; i < 12; ++i) b.actions.push_back(-0.25f * i);
  b.log_probs = {-1, -2, -3, -4, -5, -6};
  b.rewards = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 200};
  b.values = {1, 2, 3, 4, 5, 6};
  b.terminated = {0, 0, 0, 0, 0, 1};
  b.truncated = {0, 0, 1, 0, 0, 0};
  b.bootstrap_observations = {9, 8, 7, 6};
  b.last_observations = {1, 1, 1, 1, 2, 2, 2, 2};
  b.adversary_index = -1;  // several acted: adversary_indices says which, per step (RAP)
  for (int i = 0; i < 12; ++i) b.adversary_actions.push_back(0.125f * i - 0.5f);
  b.adversary_log_probs = {-0.5f, -0.25f, -1, -2, -3, -4};
  b.adversary_indices = {0, 0, 1, 1, 1, 0};
  b.episodes = {{12.5, 300, "captured", 0.7, -1}, {-3.0, 17, "attacker_arrived", -1.0, 2}};
  return b;
}

void expect_same(const ExperienceBatchData& a, const ExperienceBatchData& b) {
  EXPECT_EQ(a.sender_id, b.sender_id);
  EXPECT_EQ(a.run_id, b.run_id);
  EXPECT_EQ(a.policy_version, b.policy_version);
  EXPECT_EQ(a.batch_sequence, b.batch_sequence);
  EXPECT_EQ(a.env_count, b.env_count);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.observation_dim, b.observation_dim);
  EXPECT_EQ(a.action_dim, b.action_dim);
  EXPECT_EQ(a.observations, b.observations);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.log_probs, b.log_probs);
  EXPECT_EQ(a.rewards, b.rewards);
  EXPECT_EQ(a.values, b.values);
  EXPECT_EQ(a.terminated, b.terminated);
  EXPECT_EQ(a.truncated, b.truncated);
  EXPECT_EQ(a.bootstrap_observations, b.bootstrap_observations);
  EXPECT_EQ(a.last_observations, b.last_observations);
  EXPECT_EQ(a.adversary_index, b.adversary_index);
  EXPECT_EQ(a.adversary_actions, b.adversary_actions);
  EXPECT_EQ(a.adversary_log_probs, b.adversary_log_probs);
  EXPECT_EQ(a.adversary_indices, b.adversary_indices);
  ASSERT_EQ(a.episodes.size(), b.episodes.size());
  for (std::size_t i = 0; i < a.episodes.size(); ++i) {
    EXPECT_EQ(a.episodes[i].episode_return, b.episodes[i].episode_return);
    EXPECT_EQ(a.episodes[i].length, b.episodes[i].length);
    EXPECT_EQ(a.episodes[i].outcome, b.episodes[i].outcome);
    EXPECT_EQ(a.episodes[i].disturbance_level, b.episodes[i].disturbance_level);
    EXPECT_EQ(a.episodes[i].adversary_index, b.episodes[i].adversary_index);
  }
}

TEST(DdsChannels, LateWorkerGetsTheLatestWeightsOfEachRole) {
  dds::Participant learner(isolated("learner")), worker(isolated("worker"));
  DdsWeightsPublisher publisher(learner);
  for (std::uint64_t v = 1; v <= 5; ++v) publisher.publish(weights("protagonist", v));
  publisher.publish(weights(adversary_role(0), 2));
  DdsWeightsSubscriber subscriber(worker, "run-1");  // joins after everything was published
  PolicyWeightsMessage got;
  ASSERT_TRUE(subscriber.wait_newer("protagonist", -1, 5s, got));
  EXPECT_EQ(got.policy_version, 5u);
  EXPECT_EQ(got.parameters, weights("protagonist", 5).parameters);
  EXPECT_EQ(got.observation_normalizer, (nn::Bytes{1, 2, 3}));
  ASSERT_TRUE(subscriber.wait_newer(adversary_role(0), -1, 5s, got));
  EXPECT_EQ(got.policy_version, 2u);
  EXPECT_FALSE(subscriber.wait_newer("protagonist", 5, 200ms, got)) << "nothing newer than 5 was published";
  publisher.publish(weights("protagonist", 6));
  ASSERT_TRUE(subscriber.wait_newer("protagonist", 5, 5s, got));
  EXPECT_EQ(got.policy_version, 6u);
}

TEST(DdsChannels, WorkersFollowARestartedLearnerBackToItsCheckpoint) {
  dds::Participant worker(isolated("worker"));
  DdsWeightsSubscriber subscriber(worker, "run-1");
  PolicyWeightsMessage got;
  {
    dds::Participant first(isolated("learner-1"));
    DdsWeightsPublisher publisher(first);
    auto w = weights("protagonist", 7);
    w.sender_id = "learner/host/1";
    publisher.publish(w);
    ASSERT_TRUE(subscriber.wait_newer("protagonist", -1, 5s, got));
    EXPECT_EQ(got.policy_version, 7u);
  }
  dds::Participant second(isolated("learner-2"));
  DdsWeightsPublisher publisher(second);
  auto w = weights("protagonist", 4);  // resumed from the checkpoint of version 4
  w.sender_id = "learner/host/2";
  publisher.publish(w);
  ASSERT_TRUE(subscriber.wait_newer("protagonist", 7, 5s, got));
  EXPECT_EQ(got.policy_version, 4u);
  EXPECT_EQ(got.sender_id, "learner/host/2");
  EXPECT_FALSE(subscriber.wait_newer("protagonist", 4, 300ms, got)) << "the same learner's version 4 again";
}

TEST(DdsChannels, WeightsOfAnotherRunAreDropped) {
  dds::Participant learner(isolated("learner")), worker(isolated("worker"));
  DdsWeightsPublisher publisher(learner);
  DdsWeightsSubscriber subscriber(worker, "run-1");
  PolicyWeightsMessage got;
  EXPECT_FALSE(subscriber.wait_newer("protagonist", -1, 100ms, got));  // creates the reader
  publisher.publish(weights("protagonist", 9, "run-other"));
  EXPECT_FALSE(subscriber.wait_newer("protagonist", -1, 1s, got));
  EXPECT_GE(subscriber.dropped(), 1u);
}

TEST(DdsChannels, ExperienceArrivesWholeAndInOrder) {
  dds::Participant learner(isolated("learner")), worker(isolated("worker"));
  DdsExperienceSource source(learner, "run-1");
  DdsExperienceSink sink(worker);
  ASSERT_TRUE(dds::wait_until([&] { return sink.learners() > 0; }, 5s));
  for (std::uint64_t k = 0; k < 20; ++k) ASSERT_TRUE(sink.send(batch(k), 2000ms));
  for (std::uint64_t k = 0; k < 20; ++k) {
    const auto got = source.receive(5000ms);
    ASSERT_TRUE(got);
    expect_same(*got, batch(k));
    EXPECT_TRUE(got->check_shape().empty()) << got->check_shape();
    EXPECT_EQ(got->adversary_at(2), 1);
  }
  EXPECT_FALSE(source.receive(100ms));
}

TEST(DdsChannels, StatsRoundTripToALateMonitor) {
  dds::Participant learner(isolated("learner")), monitor(isolated("monitor"));
  DdsStatsSink sink(learner);
  LearnerStatsData s;
  s.sender_id = "learner";
  s.run_id = "run-1";
  s.algorithm = "hjarl";
  s.update = 12;
  s.total_steps = 98304;
  s.target_steps = 10000000;
  s.steps_per_second = 51234.5;
  s.episode_return_mean = -12.25;
  s.outcome_rates = {{"captured", 0.75}, {"attacker_arrived", 0.25}};
  s.losses = {{"approx_kl", 0.004}};
  s.level_edges = {0, 1, 2};
  s.level_counts = {3, 4};
  s.workers_alive = 3;
  s.timings = {{"update_seconds", 0.08}};
  sink.publish(s);
  DdsStatsSource source(monitor);
  const auto got = source.receive(5000ms);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->algorithm, "hjarl");
  EXPECT_EQ(got->update, 12u);
  EXPECT_EQ(got->total_steps, 98304u);
  EXPECT_EQ(got->steps_per_second, 51234.5);
  EXPECT_EQ(got->outcome_rates, s.outcome_rates);
  EXPECT_EQ(got->losses, s.losses);
  EXPECT_EQ(got->level_edges, s.level_edges);
  EXPECT_EQ(got->level_counts, s.level_counts);
  EXPECT_EQ(got->workers_alive, 3u);
  EXPECT_EQ(got->timings, s.timings);
}

}  // namespace
}  // namespace hjarl::rl

namespace hjarl::rl {
namespace {

// hjarl-monitor in its own process sees what a learner publishes (a sample latched before it started).
TEST(Monitor, OncePrintsTheLatestSampleAsJson) {
  dds::Participant learner(isolated("learner"));
  DdsStatsSink sink(learner);
  LearnerStatsData s;
  s.run_id = "run-m";
  s.algorithm = "hjarl";
  s.update = 7;
  s.total_steps = 57344;
  s.target_steps = 10000000;
  s.outcome_rates = {{"captured", 0.5}};
  s.episode_return_mean = NAN;  // no episode ended: JSON null, not a parse error
  sink.publish(s);
  const std::string cmd = std::string(HJARL_BINARY_DIR) + "/bin/hjarl-monitor --once --timeout 20 --domain " +
                          std::to_string(testing::exclusive_test_domain());
  FILE* f = popen(cmd.c_str(), "r");
  ASSERT_NE(f, nullptr);
  std::string out;
  char buf[4096];
  while (fgets(buf, sizeof buf, f)) out += buf;
  ASSERT_EQ(pclose(f), 0) << out;
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(j.at("run_id"), "run-m");
  EXPECT_EQ(j.at("update"), 7);
  EXPECT_EQ(j.at("total_steps"), 57344);
  EXPECT_EQ(j.at("outcome_rates").at("captured"), 0.5);
  EXPECT_TRUE(j.at("episode_return_mean").is_null());
}

TEST(Monitor, NoLearnerIsAnErrorAfterTheTimeout) {
  const std::string cmd = std::string(HJARL_BINARY_DIR) + "/bin/hjarl-monitor --once --timeout 1 --domain " +
                          std::to_string(testing::claim_test_domain()) + " 2>/dev/null";
  EXPECT_NE(std::system(cmd.c_str()), 0);
}

}  // namespace
}  // namespace hjarl::rl
