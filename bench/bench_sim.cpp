// Environment steps per second per core, with disturbances, and SUNDIALS' overhead against plain RK4.
//   build/bin/bench_sim [--benchmark_filter=...]
// The policy is a cheap fixed linear controller (a = clip(W obs + b)), standing in for the MLP of hjarl_nn
// until the learner's inference is wired in: the figures are the simulation's, not a full rollout's.
// Value functions: results/value_functions/sig_1v1 and sig_1v0 when present (the shipped 45^4 and 100^2);
// otherwise, and for Dubins and the quadrotor, coarse grids solved here (see the log line printed at start).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/solve_config.hpp"
#include "hjarl/hj/value_function_file.hpp"
#include "hjarl/sim/basic_disturbances.hpp"
#include "hjarl/sim/game_attackers.hpp"
#include "hjarl/sim/hj_disturbance.hpp"
#include "hjarl/sim/integrator.hpp"
#include "hjarl/sim/pendulum.hpp"
#include "hjarl/sim/quadrotor.hpp"
#include "hjarl/sim/reach_avoid_dubins.hpp"
#include "hjarl/sim/reach_avoid_sig.hpp"
#include "hjarl/sim/task_config.hpp"
#include "hjarl/sim/vector_environment.hpp"

namespace {

using namespace hjarl;
using namespace hjarl::sim;

hj::ValueFunction solve_yaml(const std::string& yaml) {
  auto doc = config::load_string(yaml, "bench_sim");
  return hj::solve_value_function(hj::read_solve_config(doc).value_functions.at(0));
}

hj::ValueFunction load_or_solve(const char* name, const std::string& yaml) {
  // bench/CMakeLists.txt passes no source directory: the repository is the parent of this file's folder.
  const auto path = std::filesystem::path(__FILE__).parent_path().parent_path() / "results/value_functions" / name;
  if (std::filesystem::exists(path.string() + ".json")) {
    auto vf = hj::load_value_function(path);
    std::fprintf(stderr, "bench_sim: %s loaded from %s (%s)\n", name, path.c_str(), vf.grid.describe().c_str());
    return vf;
  }
  auto vf = solve_yaml(yaml);
  std::fprintf(stderr, "bench_sim: %s solved here (%s)\n", name, vf.grid.describe().c_str());
  return vf;
}

const hj::ValueFunction& sig_1v1() {
  static const auto vf = load_or_solve("sig_1v1", R"(
value_functions:
  - {name: sig_1v1, system: sig_1v1, grid: {lo: [-1,-1,-1,-1], hi: [1,1,1,1], points: [45,45,45,45]}, mode: reach_avoid,
     time: {horizon: 2.5}, solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}}
)");
  return vf;
}
const hj::ValueFunction& sig_1v0() {
  static const auto vf = load_or_solve("sig_1v0", R"(
value_functions:
  - {name: sig_1v0, system: sig_1v0, grid: {lo: [-1,-1], hi: [1,1], points: [100,100]}, mode: brt,
     time: {horizon: 2.0}, solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}}
)");
  return vf;
}
const hj::ValueFunction& dubins_1v0() {
  static const auto vf = load_or_solve("dubins_1v0", R"(
value_functions:
  - {name: dubins_1v0, system: dubins_1v0, grid: {lo: [-1.1,-1.1,-3.141592653589793], hi: [1.1,1.1,3.141592653589793],
     points: [61,61,72], periodic: [false,false,true]}, mode: brt, time: {horizon: 15.0},
     solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}}
)");
  return vf;
}
const hj::ValueFunction& quadrotor_vf() {
  static const auto vf = load_or_solve("quadrotor_level_1.0", R"(
value_functions:
  - name: quadrotor
    system: quadrotor_6d
    levels: [1.0]
    grid: {lo: [-1.309,-1.309,-1.309,-3.1416,-3.1416,-3.1416], hi: [1.309,1.309,1.309,3.1416,3.1416,3.1416],
           points: [11,11,11,11,11,11]}
    mode: max_over_time
    time: {horizon: 0.5}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
)");
  return vf;
}

// a = clip(W obs + b): W a fixed pseudo-random matrix of small entries, b a bias (quadrotor: near hover).
struct LinearPolicy {
  int n_obs, n_act;
  std::vector<float> w, b;
  LinearPolicy(const EnvSpec& s, float bias) : n_obs(s.observation.dim()), n_act(s.action.dim()) {
    RandomStream r(17);
    for (int i = 0; i < n_obs * n_act; ++i) w.push_back(static_cast<float>(r.uniform(-0.05, 0.05)));
    b.assign(n_act, bias);
  }
  void act(const std::vector<float>& obs, std::vector<float>& a) const {
    for (int j = 0; j < n_act; ++j) {
      float v = b[j];
      for (int i = 0; i < n_obs; ++i) v += w[j * n_obs + i] * obs[i];
      a[j] = std::clamp(v, -1.0f, 1.0f);
    }
  }
};

void run(benchmark::State& state, Environment& env, DisturbanceSource* src, float bias) {
  env.set_disturbance(src);
  const LinearPolicy policy(env.spec(), bias);
  std::vector<float> obs(env.spec().observation.dim()), a(env.spec().action.dim());
  RandomStream rng = RandomStream::for_stream(1, 0);
  env.reset(rng, obs);
  std::int64_t episodes = 0;
  for (auto _ : state) {
    policy.act(obs, a);
    const auto r = env.step(a, obs);
    if (r.terminated || r.truncated) {
      env.reset(rng, obs);
      ++episodes;
    }
    benchmark::DoNotOptimize(obs.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["env_steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["episodes"] = static_cast<double>(episodes);
}

// Arg: 1 for `observation: relative` (the shipped SIG training configs), 0 for the raw positions.
ReachAvoidSigConfig sig_config(const benchmark::State& state) {
  ReachAvoidSigConfig c;
  c.relative_observation = state.range(0) != 0;
  return c;
}

void BM_SigHjAttacker(benchmark::State& state) {
  hj::LocalValueFunction v1v1(sig_1v1()), v1v0(sig_1v0());
  SigHjAttacker attacker(v1v1, v1v0);
  ReachAvoidSig env(sig_config(state));
  run(state, env, &attacker, 0.0f);
}
BENCHMARK(BM_SigHjAttacker)->Arg(0)->Arg(1);

void BM_SigScripted(benchmark::State& state) {
  ScriptedAttacker attacker;
  ReachAvoidSig env(sig_config(state));
  run(state, env, &attacker, 0.0f);
}
BENCHMARK(BM_SigScripted)->Arg(0)->Arg(1);

void BM_DubinsHjAttacker(benchmark::State& state) {
  hj::LocalValueFunction vf(dubins_1v0());
  DubinsHjAttacker attacker(vf);
  ReachAvoidDubins env;
  run(state, env, &attacker, 0.0f);
}
BENCHMARK(BM_DubinsHjAttacker);

constexpr float kHoverBias = -0.11f;  // 2 / 2.25 - 1: the motor command of hover

void BM_QuadrotorHj(benchmark::State& state) {
  hj::LocalValueFunction vf(quadrotor_vf());
  HjDisturbance hj_source = HjDisturbance::fixed({1.0, &vf});
  QuadrotorConfig c;
  c.integrator.kind = static_cast<IntegratorKind>(state.range(0));
  Quadrotor env(c);
  run(state, env, &hj_source, kHoverBias);
  state.SetLabel(integrator_name(c.integrator.kind));
}
BENCHMARK(BM_QuadrotorHj)->Arg(0)->Arg(1)->Arg(2);

void BM_QuadrotorHjBoltzmann(benchmark::State& state) {
  hj::LocalValueFunction vf(quadrotor_vf());
  std::vector<HjLevel> levels;
  std::vector<double> energies;
  for (int i = 0; i <= 20; ++i) levels.push_back({0.1 * i, &vf}), energies.push_back(0.1 * i);
  HjDisturbance src("hj_boltzmann", levels, boltzmann_probabilities(energies, 1.0));
  Quadrotor env;
  run(state, env, &src, kHoverBias);
}
BENCHMARK(BM_QuadrotorHjBoltzmann);

void BM_QuadrotorRandom(benchmark::State& state) {
  RandomDisturbance src(std::vector<double>{6.36e-3, 6.36e-3, 0.0});
  QuadrotorConfig c;
  c.integrator.kind = static_cast<IntegratorKind>(state.range(0));
  Quadrotor env(c);
  run(state, env, &src, kHoverBias);
  state.SetLabel(integrator_name(c.integrator.kind));
}
BENCHMARK(BM_QuadrotorRandom)->Arg(0)->Arg(1)->Arg(2);

void BM_Pendulum(benchmark::State& state) {
  Pendulum env;
  run(state, env, nullptr, 0.0f);
}
BENCHMARK(BM_Pendulum);

// VectorEnvironment of the shipped game task (configs/envs/sig_game.yaml, HJ attacker), N = 64 envs, with the
// attacker's value-function queries batched (one query per value function per step, Arg 1) or per env (Arg 0).
// Items are env steps. The value functions are local here, so batching saves no round trips, only calls.
void BM_VectorSigHj(benchmark::State& state) {
  const auto root = std::filesystem::path(__FILE__).parent_path().parent_path();
  const TaskConfig task = load_task_config((root / "configs/envs/sig_game.yaml").string());
  const auto resolver = [](const std::string& name) -> std::shared_ptr<hj::ValueFunctionSource> {
    if (name == "sig_1v1") return std::make_shared<hj::LocalValueFunction>(sig_1v1());
    if (name == "sig_1v0") return std::make_shared<hj::LocalValueFunction>(sig_1v0());
    return nullptr;
  };
  constexpr int kEnvs = 64;
  VectorEnvironment venv(task, kEnvs, 0, resolver, VectorOptions{state.range(0) != 0});
  const LinearPolicy policy(venv.spec(), 0.0f);
  const int od = venv.observation_dim(), ad = venv.action_dim();
  venv.reset();
  for (auto _ : state) {
    const auto obs = venv.observations();
    const auto act = venv.actions();
    for (int i = 0; i < kEnvs; ++i)
      for (int j = 0; j < ad; ++j) {
        float v = policy.b[j];
        for (int k = 0; k < od; ++k) v += policy.w[j * od + k] * obs[i * od + k];
        act[i * ad + j] = std::clamp(v, -1.0f, 1.0f);
      }
    venv.step();
    benchmark::DoNotOptimize(venv.rewards().data());
  }
  state.SetItemsProcessed(state.iterations() * kEnvs);
  state.counters["env_steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * kEnvs), benchmark::Counter::kIsRate);
  state.counters["episodes"] = static_cast<double>(venv.finished_episodes());
  state.SetLabel(state.range(0) ? "batched queries" : "per-env queries");
}
BENCHMARK(BM_VectorSigHj)->Arg(1)->Arg(0);

// VectorEnvironment of the shipped quadrotor task (configs/envs/quadrotor.yaml: hj_boltzmann over 21 levels), N = 64,
// batched per physics step and level in use (Arg 1) or per env (Arg 0). Every level is served by the one coarse
// level-1.0 solve of quadrotor_vf() with the disturbance set scaled (shared_value_function), so the interpolation
// cost is that of a 11^6 grid, not of the shipped 15^6 ones.
void BM_VectorQuadrotorHjBoltzmann(benchmark::State& state) {
  const auto root = std::filesystem::path(__FILE__).parent_path().parent_path();
  const TaskConfig task = load_task_config((root / "configs/envs/quadrotor.yaml").string(),
                                           {"task.disturbance.shared_value_function=true"});
  const auto resolver = [](const std::string& name) -> std::shared_ptr<hj::ValueFunctionSource> {
    if (name == "quadrotor") return std::make_shared<hj::LocalValueFunction>(quadrotor_vf());
    return nullptr;
  };
  constexpr int kEnvs = 64;
  VectorEnvironment venv(task, kEnvs, 0, resolver, VectorOptions{state.range(0) != 0});
  venv.reset();
  std::fill(venv.actions().begin(), venv.actions().end(), kHoverBias);
  for (auto _ : state) {
    venv.step();
    benchmark::DoNotOptimize(venv.rewards().data());
  }
  std::int64_t queries = 0;
  for (const auto& b : venv.level_batches()) queries += b->source_queries();
  state.SetItemsProcessed(state.iterations() * kEnvs);
  state.counters["env_steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * kEnvs), benchmark::Counter::kIsRate);
  // Per-env mode sends one query per env and physics step (2 x 64 per step), counted by no batch.
  if (state.range(0)) state.counters["queries_per_step"] = static_cast<double>(queries) / static_cast<double>(state.iterations());
  state.counters["episodes"] = static_cast<double>(venv.finished_episodes());
  state.SetLabel(state.range(0) ? "batched per level" : "per-env queries");
}
BENCHMARK(BM_VectorQuadrotorHjBoltzmann)->Arg(1)->Arg(0);

// N quadrotors stacked into one ODE of 13 N states: what one integrator call costs per body, to see whether
// batching a worker's environments amortises SUNDIALS' per-call overhead.
class StackedQuadrotors final : public OdeSystem {
 public:
  explicit StackedQuadrotors(int n) : n_(n) {}
  int dim() const override { return kQuadrotorStateDim * n_; }
  void rhs(double, const double* y, double* ydot) override {
    const double torque[3] = {1e-4, -1e-4, 0.0};
    for (int i = 0; i < n_; ++i)
      quadrotor_rhs(params_, y + i * kQuadrotorStateDim, 0.27, torque, ydot + i * kQuadrotorStateDim);
  }

 private:
  int n_;
  QuadrotorParams params_;
};

void BM_IntegratorPerBody(benchmark::State& state) {
  const auto kind = static_cast<IntegratorKind>(state.range(0));
  const int n = static_cast<int>(state.range(1));
  StackedQuadrotors sys(n);
  IntegratorConfig c;
  c.kind = kind;
  auto integ = make_integrator(sys, c);
  std::vector<double> y(sys.dim());
  for (int i = 0; i < n; ++i) {
    y[i * 13 + 2] = 1.0;
    y[i * 13 + 6] = 1.0;
    y[i * 13 + 10] = 0.1 * i;
  }
  const std::vector<double> y0 = y;
  double t = 0;
  long k = 0;
  for (auto _ : state) {
    integ->advance(t, 0.005, y);
    t += 0.005;
    if (++k % 200 == 0) y = y0, t = 0;  // stay near hover
    benchmark::DoNotOptimize(y.data());
  }
  state.SetItemsProcessed(state.iterations() * n);  // body-steps
  state.SetLabel(integrator_name(kind) + " x" + std::to_string(n));
  state.counters["rhs_per_step"] = static_cast<double>(integ->rhs_evaluations()) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_IntegratorPerBody)->ArgsProduct({{0, 1, 2}, {1, 16, 64}});

}  // namespace

BENCHMARK_MAIN();
