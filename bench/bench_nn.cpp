// hjarl_nn: single-observation policy inference (what a worker or the robot bridge does per step) and one
// PPO-shaped minibatch step (forward, Gaussian log-prob and its backward, value loss, backward through both
// networks, gradient clipping, Adam) for the paper's 64-64 tanh agents, in float.
//   build/bin/bench_nn
#include <random>

#include <benchmark/benchmark.h>

#include "hjarl/nn/actor_critic.hpp"
#include "hjarl/nn/adam.hpp"
#include "hjarl/nn/gaussian.hpp"
#include "hjarl/nn/gradient_clipping.hpp"
#include "hjarl/nn/init.hpp"
#include "hjarl/nn/losses.hpp"

namespace {

using namespace hjarl::nn;

ActorCritic<float> make_model(Index obs_dim, Index act_dim) {
  ActorCriticSpec spec;
  spec.obs_dim = obs_dim;
  spec.act_dim = act_dim;
  ActorCritic<float> model(spec);
  std::mt19937_64 rng(1);
  orthogonal_init(model, rng);
  return model;
}

// Action dimension per observation dimension of the paper's tasks: 4 (SIG 1v1 state, 2D velocity), 6 (Dubins
// 1v1, 2 controls), 17 (a MuJoCo-sized observation, 6 actions).
Index act_dim_for(Index obs_dim) { return obs_dim == 4 ? 2 : obs_dim == 6 ? 2 : 6; }

void BM_PolicyMeanSingleObservation(benchmark::State& state) {
  const Index obs_dim = state.range(0);
  const auto model = make_model(obs_dim, act_dim_for(obs_dim));
  ActorCriticWorkspace<float> ws(model, 1);
  Vector<float> obs = Vector<float>::Random(obs_dim);
  for (auto _ : state) {
    const auto mu = mean_action(model, ws, obs);
    benchmark::DoNotOptimize(mu.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PolicyMeanSingleObservation)->Arg(4)->Arg(6)->Arg(17);

// What a worker does per environment step: mean, sample, log-prob of the sample, and the value.
void BM_ActSampleLogProbValue(benchmark::State& state) {
  const Index obs_dim = state.range(0);
  const Index act_dim = act_dim_for(obs_dim);
  const auto model = make_model(obs_dim, act_dim);
  ActorCriticWorkspace<float> ws(model, 1);
  Vector<float> obs = Vector<float>::Random(obs_dim), action(act_dim), log_prob(1);
  std::mt19937_64 rng(3);
  for (auto _ : state) {
    forward(model, ws, obs);
    sample_gaussian(ws.mean().col(0), model.log_std(), rng, action);
    gaussian_log_prob(ws.mean(), model.log_std(), action, log_prob);
    benchmark::DoNotOptimize(log_prob[0] + ws.values()[0]);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ActSampleLogProbValue)->Arg(4)->Arg(6)->Arg(17);

void BM_MinibatchForwardBackward(benchmark::State& state) {
  const Index obs_dim = state.range(0);
  const Index act_dim = act_dim_for(obs_dim);
  const Index n = state.range(1);
  auto model = make_model(obs_dim, act_dim);
  ActorCriticWorkspace<float> ws(model, n);
  const Matrix<float> obs = Matrix<float>::Random(obs_dim, n);
  const Matrix<float> actions = Matrix<float>::Random(act_dim, n);
  const Vector<float> returns = Vector<float>::Random(n);
  Vector<float> log_prob(n), dlog_prob = Vector<float>::Constant(n, -1.0f / static_cast<float>(n));
  Vector<float> dvalues(n), dlog_std(act_dim), grad(model.num_parameters());
  Matrix<float> dmean(act_dim, n);
  for (auto _ : state) {
    forward(model, ws, obs);
    gaussian_log_prob(ws.mean(), model.log_std(), actions, log_prob);
    gaussian_log_prob_backward(ws.mean(), model.log_std(), actions, dlog_prob, dmean, dlog_std);
    value_loss(ws.values(), returns, dvalues);
    backward(model, ws, dmean, dlog_std, dvalues, grad);
    benchmark::DoNotOptimize(grad.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_MinibatchForwardBackward)->Args({4, 64})->Args({6, 64})->Args({17, 64});

// The same plus clipping and the Adam step: one PPO minibatch iteration of the networks.
void BM_MinibatchStepWithAdam(benchmark::State& state) {
  const Index obs_dim = state.range(0);
  const Index act_dim = act_dim_for(obs_dim);
  const Index n = 64;
  auto model = make_model(obs_dim, act_dim);
  ActorCriticWorkspace<float> ws(model, n);
  Adam<float> adam(model.num_parameters(), {0.9, 0.999, 1e-5});
  const Matrix<float> obs = Matrix<float>::Random(obs_dim, n);
  const Matrix<float> actions = Matrix<float>::Random(act_dim, n);
  const Vector<float> returns = Vector<float>::Random(n);
  Vector<float> log_prob(n), dlog_prob = Vector<float>::Constant(n, -1.0f / static_cast<float>(n));
  Vector<float> dvalues(n), dlog_std(act_dim), grad(model.num_parameters());
  Matrix<float> dmean(act_dim, n);
  for (auto _ : state) {
    forward(model, ws, obs);
    gaussian_log_prob(ws.mean(), model.log_std(), actions, log_prob);
    gaussian_log_prob_backward(ws.mean(), model.log_std(), actions, dlog_prob, dmean, dlog_std);
    value_loss(ws.values(), returns, dvalues);
    backward(model, ws, dmean, dlog_std, dvalues, grad);
    clip_grad_norm(grad, 0.5f);
    adam.step(model.parameters(), grad, 1e-6);  // tiny lr: the parameters stay in the tanh's working range
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_MinibatchStepWithAdam)->Arg(4)->Arg(6)->Arg(17);

}  // namespace

BENCHMARK_MAIN();
