// hjarl_worker: a rollout worker's sampling throughput (batched policy inference over its environments, action
// noise, log-probs, environment steps, episode bookkeeping) in env steps per second of one thread, for the
// pendulum and for the SIG game against the HJ attacker (value functions from results/value_functions; the
// benchmark is skipped without them), with the paper's game batch (4 envs x 2048 steps) and 64-64 tanh networks.
//   build/bin/bench_worker
#include <filesystem>
#include <random>

#include <benchmark/benchmark.h>

#include "hjarl/nn/init.hpp"
#include "hjarl/nn/serialisation.hpp"
#include "hjarl/worker/rollout_worker.hpp"

namespace {

using namespace hjarl;
using namespace std::chrono_literals;

void run_collect(benchmark::State& state, const sim::TaskConfig& task, sim::ValueFunctionResolver resolver) {
  rl::InProcessWeights weights;
  rl::RecordingExperienceSink sink;
  worker::RolloutWorkerConfig config;
  config.num_envs = static_cast<int>(state.range(0));
  config.num_steps = 2048;
  config.run_id = "bench";
  worker::RolloutWorker w(config, task, std::move(resolver), weights, sink);
  nn::ActorCriticSpec spec;
  spec.obs_dim = w.spec().observation.dim();
  spec.act_dim = w.spec().action.dim();
  nn::ActorCritic<float> model(spec);
  std::mt19937_64 rng(1);
  nn::orthogonal_init(model, rng);
  rl::PolicyWeightsMessage m;
  m.run_id = std::string("bench");
  m.parameters = nn::save_parameters(model);
  weights.publish(m);
  if (!w.follow_weights(0ms)) {
    state.SkipWithError("weights refused");
    return;
  }
  rl::ExperienceBatchData batch;
  for (auto _ : state) {
    w.collect(batch);
    benchmark::DoNotOptimize(batch.log_probs.data());
  }
  state.counters["env_steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()) * config.num_envs *
                                                             config.num_steps, benchmark::Counter::kIsRate);
}

void BM_CollectPendulum(benchmark::State& state) {
  sim::TaskConfig task;
  task.name = "pendulum";
  task.env = sim::PendulumConfig{};
  run_collect(state, task, [](const std::string&) { return nullptr; });
}
BENCHMARK(BM_CollectPendulum)->Arg(4)->Arg(16)->Unit(benchmark::kMillisecond);

void BM_CollectSigHjAttacker(benchmark::State& state) {
  const std::string dir = "results/value_functions";
  if (!std::filesystem::exists(dir + "/sig_1v1.npy")) {
    state.SkipWithError("results/value_functions/sig_1v1.npy missing: hjarl-solver solve -c configs/sig_game.yaml");
    return;
  }
  sim::TaskConfig task;
  task.name = "reach_avoid_sig";
  task.env = sim::ReachAvoidSigConfig{};
  task.disturbance.kind = sim::DisturbanceKind::hj_attacker;
  task.disturbance.value_function_1v1 = "sig_1v1";
  task.disturbance.value_function_1v0 = "sig_1v0";
  run_collect(state, task, worker::file_value_function_resolver(dir, "configs/sig_game.yaml"));
}
BENCHMARK(BM_CollectSigHjAttacker)->Arg(4)->Arg(16)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
