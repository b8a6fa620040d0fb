// Following weight updates allocates nothing once the worker has its first weights: the message is received
// into the worker's buffers, the parameters and the observation statistics are loaded in place. As in test_nn,
// this executable interposes malloc (glibc lets a program replace malloc/free and friends; the replacements
// forward to glibc's __libc_* entry points) and counts calls made while the calling thread counts.
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <cerrno>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "hjarl/nn/actor_critic.hpp"
#include "hjarl/nn/adam.hpp"
#include "hjarl/nn/gaussian.hpp"
#include "hjarl/nn/gradient_clipping.hpp"
#include "hjarl/nn/init.hpp"
#include "hjarl/nn/losses.hpp"
#include "hjarl/nn/serialisation.hpp"

#include "../support/malloc_counter.hpp"

#include "hjarl/nn/init.hpp"
#include "hjarl/nn/serialisation.hpp"
#include "hjarl/worker/rollout_worker.hpp"

namespace hjarl::worker {
namespace {

using namespace std::chrono_literals;

using AllocationCounter = hjarl::testing::MallocCounter;

rl::PolicyWeightsMessage weights_message(const nn::ActorCritic<float>& model, const rl::RunningMeanStd& rms,
                                         std::uint64_t version) {
  rl::PolicyWeightsMessage m;
  m.run_id = std::string("t");  // (assigning the literal trips a GCC 12 -Wrestrict false positive)
  m.policy_version = version;
  m.parameters = nn::save_parameters(model);
  m.observation_normalizer = rl::save_running_mean_std(rms);
  return m;
}

TEST(WorkerAllocation, TheHookSeesAllocations) {
  long seen = 0;
  {
    AllocationCounter counter;
    std::vector<int> v(100);
    v[0] = 1;
    seen = counter.count();
  }
  EXPECT_GE(seen, 1);
}

TEST(WorkerAllocation, FollowingWeightUpdatesAllocatesNothing) {
  sim::TaskConfig task;
  task.name = "pendulum";
  task.env = sim::PendulumConfig{};
  nn::ActorCriticSpec spec;
  spec.obs_dim = 3;
  spec.act_dim = 1;
  nn::ActorCritic<float> model(spec);
  std::mt19937_64 rng(1);
  nn::orthogonal_init(model, rng);
  rl::RunningMeanStd rms(3);
  rl::InProcessWeights weights;
  rl::RecordingExperienceSink sink;
  RolloutWorkerConfig config;
  config.run_id = "t";
  RolloutWorker worker(config, task, [](const std::string&) { return nullptr; }, weights, sink);
  weights.publish(weights_message(model, rms, 0));
  ASSERT_TRUE(worker.follow_weights(0ms));  // the first weights build the networks: allocations expected
  for (std::uint64_t version = 1; version <= 3; ++version) {
    model.parameters()[0] += 0.5f;  // new values, same architecture
    nn::Matrix<double> seen = nn::Matrix<double>::Constant(3, 4, static_cast<double>(version));
    rms.update(seen);
    weights.publish(weights_message(model, rms, version));
    long allocations = 0;
    {
      AllocationCounter counter;
      const bool followed = worker.follow_weights(0ms);
      allocations = counter.count();
      ASSERT_TRUE(followed);
    }
    EXPECT_EQ(allocations, 0) << "version " << version;
    EXPECT_EQ(worker.policy_version(), static_cast<std::int64_t>(version));
  }
}

// With learned adversaries (RAP, 2 of them): following both roles' weights and collecting a batch of the same
// shape allocate nothing once the first weights and the first batch are in.
TEST(WorkerAllocation, AdversaryWeightsAndBatchesAllocateNothing) {
  sim::TaskConfig task;
  task.name = "pendulum";
  sim::PendulumConfig pendulum;
  pendulum.max_steps = 30;  // episodes end (and restart, with a fresh draw) inside the batches
  task.env = pendulum;
  task.disturbance.kind = sim::DisturbanceKind::external;
  nn::ActorCriticSpec spec;
  spec.obs_dim = 3;
  spec.act_dim = 1;
  nn::ActorCritic<float> model(spec), adversary0(spec), adversary1(spec);
  std::mt19937_64 rng(1);
  nn::orthogonal_init(model, rng);
  nn::orthogonal_init(adversary0, rng);
  nn::orthogonal_init(adversary1, rng);
  rl::RunningMeanStd rms(3);
  rl::InProcessWeights weights;
  rl::RecordingExperienceSink sink;
  RolloutWorkerConfig config;
  config.run_id = "t";
  config.num_envs = 2;
  config.num_steps = 64;
  config.adversaries = 2;
  RolloutWorker worker(config, task, [](const std::string&) { return nullptr; }, weights, sink);
  const auto publish = [&](std::uint64_t version) {
    rl::PolicyWeightsMessage a0 = weights_message(adversary0, rms, version), a1 = weights_message(adversary1, rms, version);
    a0.role = rl::adversary_role(0);
    a1.role = rl::adversary_role(1);
    weights.publish(a0);
    weights.publish(a1);
    weights.publish(weights_message(model, rms, version));
  };
  publish(0);
  ASSERT_TRUE(worker.follow_weights(0ms));
  rl::ExperienceBatchData batch;
  worker.collect(batch);  // sizes the batch's arrays
  worker.collect(batch);
  for (std::uint64_t version = 1; version <= 3; ++version) {
    adversary1.parameters()[0] += 0.5f;
    publish(version);
    long allocations = 0;
    {
      AllocationCounter counter;
      const bool followed = worker.follow_weights(0ms);
      allocations = counter.count();
      ASSERT_TRUE(followed);
    }
    EXPECT_EQ(allocations, 0) << "version " << version;
    // Episode summaries carry an outcome name (a std::string per ended episode): count the steps' work only.
    long collect_allocations = 0;
    {
      AllocationCounter counter;
      worker.collect(batch);
      collect_allocations = counter.count();
    }
    EXPECT_LE(collect_allocations, static_cast<long>(2 * batch.episodes.size() + 4)) << "version " << version;
  }
}

}  // namespace
}  // namespace hjarl::worker
