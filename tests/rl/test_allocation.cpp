// ppo_update (every epoch and minibatch, the shuffle, the optimiser steps) and GAE allocate nothing once the
// buffer, the workspace and the optimiser exist (ppo.hpp, gae.hpp). As in test_nn, this executable interposes
// malloc (glibc lets a program replace malloc/free and friends; the replacements forward to glibc's __libc_*
// entry points) and counts the calls made while the calling thread counts. Only test_rl is affected.
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <cerrno>
#include <random>
#include <vector>

#include <gtest/gtest.h>


#include "../support/malloc_counter.hpp"

#include "hjarl/nn/gaussian.hpp"
#include "hjarl/nn/init.hpp"
#include "hjarl/rl/ppo.hpp"

namespace hjarl::rl {
namespace {

using AllocationCounter = hjarl::testing::MallocCounter;

TEST(RlAllocation, TheHookSeesEigenAndOperatorNew) {
  long seen = 0;
  {
    AllocationCounter counter;
    std::vector<int> v(10);
    nn::Matrix<float> m(8, 8);
    m.setZero();
    v[0] = static_cast<int>(m(0, 0));
    seen = counter.count();
  }
  EXPECT_GE(seen, 2);
}

TEST(RlAllocation, PpoUpdateAndGaeAllocateNothing) {
  nn::ActorCriticSpec spec;
  spec.obs_dim = 4;
  spec.act_dim = 2;
  nn::ActorCritic<float> model(spec);
  std::mt19937_64 rng(1);
  nn::orthogonal_init(model, rng);
  RolloutBuffer<float> buffer(4, 2, 64, 4);
  for (nn::Index i = 0; i < buffer.size(); ++i) {
    for (nn::Index d = 0; d < 4; ++d) buffer.obs(d, i) = static_cast<float>(nn::standard_normal(rng));
    for (nn::Index d = 0; d < 2; ++d) buffer.actions(d, i) = static_cast<float>(nn::standard_normal(rng));
    buffer.log_probs[i] = -2.5f;
    buffer.rewards[i] = static_cast<float>(nn::standard_normal(rng));
    buffer.terminated[static_cast<std::size_t>(i)] = i % 37 == 0;
    buffer.truncated[static_cast<std::size_t>(i)] = i % 53 == 1;
  }
  PpoConfig config;
  config.num_minibatches = 5;  // a ragged last minibatch too (256 = 4 x 52 + 48)
  config.update_epochs = 3;
  config.target_kl = 0.0;
  PpoOptimiser<float> optimiser(model, config);
  PpoWorkspace<float> ws(model, buffer.size(), config.minibatch_size(buffer.size()));
  long allocations = 0;
  PpoStats stats;
  {
    AllocationCounter counter;
    buffer.compute_advantages(0.99, 0.95);
    stats = ppo_update(model, optimiser, buffer, config, {3e-4, 3e-4}, rng, ws);
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(stats.minibatch_steps, 15);  // the loop really ran: 3 epochs x 5 minibatches
}

}  // namespace
}  // namespace hjarl::rl
