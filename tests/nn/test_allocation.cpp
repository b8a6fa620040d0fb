// After warm-up, single-observation inference and a whole batched forward/backward/optimiser step allocate
// nothing. Eigen allocates with malloc, not operator new, so this executable interposes malloc itself
// (glibc supports replacing malloc/free/calloc/realloc and the aligned variants; the replacements forward to
// glibc's __libc_* entry points) and counts calls made while the calling thread has counting switched on.
// operator new reaches these too (libstdc++'s operator new calls malloc). Only test_nn is affected.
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

namespace hjarl::nn {
namespace {

using AllocationCounter = hjarl::testing::MallocCounter;

TEST(Allocation, TheHookSeesOperatorNewAndEigen) {
  long seen = 0;
  {
    AllocationCounter counter;
    std::vector<int> v(100);
    Matrix<float> m(50, 50);
    m.setZero();
    v[0] = static_cast<int>(m(0, 0));
    seen = counter.count();
  }
  EXPECT_GE(seen, 2);  // one for the vector, one for the matrix: the zero counts below are not vacuous
}

ActorCriticSpec spec_for(Index obs_dim, Index act_dim) {
  ActorCriticSpec spec;
  spec.obs_dim = obs_dim;
  spec.act_dim = act_dim;
  return spec;
}

class ZeroAllocation : public ::testing::TestWithParam<Index> {};

TEST_P(ZeroAllocation, SingleObservationInference) {
  const Index obs_dim = GetParam();
  ActorCritic<float> model(spec_for(obs_dim, 3));
  std::mt19937_64 rng(1);
  orthogonal_init(model, rng);
  ActorCriticWorkspace<float> ws(model, 1);
  Vector<float> obs = Vector<float>::Random(obs_dim);
  Vector<float> action(3);
  float sum = 0;
  (void)mean_action(model, ws, obs);  // warm-up

  AllocationCounter counter;
  for (int k = 0; k < 100; ++k) {
    obs[0] = static_cast<float>(k) * 0.01f;
    const auto mu = mean_action(model, ws, obs);
    sample_gaussian(mu, model.log_std(), rng, action);
    sum += action[0] + value(model, ws, obs);
  }
  EXPECT_EQ(counter.count(), 0);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST_P(ZeroAllocation, BatchedForwardBackwardAndOptimiserStep) {
  const Index obs_dim = GetParam();
  const Index act_dim = 3, max_batch = 64;
  ActorCritic<float> model(spec_for(obs_dim, act_dim));
  std::mt19937_64 rng(2);
  orthogonal_init(model, rng);
  ActorCriticWorkspace<float> ws(model, max_batch);
  Adam<float> adam(model.num_parameters(), {0.9, 0.999, 1e-5});
  const Matrix<float> obs = Matrix<float>::Random(obs_dim, max_batch);
  const Matrix<float> actions = Matrix<float>::Random(act_dim, max_batch);
  const Vector<float> returns = Vector<float>::Random(max_batch);
  Vector<float> log_prob(max_batch), dlog_prob(max_batch), dvalues(max_batch), dlog_std(act_dim);
  Matrix<float> dmean(act_dim, max_batch);
  Vector<float> grad(model.num_parameters());
  const Bytes weights = save_parameters(model);
  ActorCritic<float> receiver(model.spec());

  // One minibatch step of an actor-critic update on the first n columns.
  const auto step = [&](Index n) {
    forward(model, ws, obs.leftCols(n));
    auto lp = log_prob.head(n);
    gaussian_log_prob(ws.mean(), model.log_std(), actions.leftCols(n), lp);
    dlog_prob.head(n).setConstant(-1.0f / static_cast<float>(n));
    auto dm = dmean.leftCols(n);
    gaussian_log_prob_backward(ws.mean(), model.log_std(), actions.leftCols(n), dlog_prob.head(n), dm, dlog_std);
    gaussian_entropy_backward(-0.01f, dlog_std);
    auto dv = dvalues.head(n);
    value_loss(ws.values(), returns.head(n), dv);
    backward(model, ws, dm, dlog_std, dv, grad);
    clip_grad_norm(grad, 0.5f);
    adam.step(model.parameters(), grad, 3e-4);
  };
  step(max_batch);  // warm-up
  step(17);
  load_parameters(receiver, weights);

  AllocationCounter counter;
  for (int k = 0; k < 10; ++k) {
    step(max_batch);
    step(17);  // a partial last minibatch reuses the same workspace
  }
  load_parameters(receiver, weights);  // a worker taking a weight broadcast
  EXPECT_EQ(counter.count(), 0);
}

INSTANTIATE_TEST_SUITE_P(ObsDims, ZeroAllocation, ::testing::Values(4, 6, 17));

}  // namespace
}  // namespace hjarl::nn
