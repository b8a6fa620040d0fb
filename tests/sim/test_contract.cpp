// One contract that every environment and every disturbance source passes: spec sizes, finite outputs,
// reset determinism (bit for bit), termination vs truncation at the horizon, step() refused outside an
// episode, the info fields, and no heap allocation in reset/step after warm-up.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hjarl/sim/basic_disturbances.hpp"
#include "hjarl/sim/game_attackers.hpp"
#include "hjarl/sim/hj_disturbance.hpp"
#include "hjarl/sim/pendulum.hpp"
#include "hjarl/sim/quadrotor.hpp"
#include "hjarl/sim/reach_avoid_dubins.hpp"
#include "hjarl/sim/reach_avoid_sig.hpp"
#include "sim_test_support.hpp"

namespace hjarl::sim {
namespace {

// Local value functions, one per process (the sources hold references).
hj::LocalValueFunction& local(const hj::ValueFunction& vf) {
  static std::vector<std::pair<const hj::ValueFunction*, std::unique_ptr<hj::LocalValueFunction>>> cache;
  for (auto& [key, p] : cache)
    if (key == &vf) return *p;
  cache.emplace_back(&vf, std::make_unique<hj::LocalValueFunction>(vf));
  return *cache.back().second;
}

using EnvFactory = std::function<std::unique_ptr<Environment>(int max_steps)>;
using SourceFactory = std::function<std::unique_ptr<DisturbanceSource>()>;

struct Case {
  std::string name;
  EnvFactory env;
  SourceFactory source;  // empty: no source at all (nullptr)
};

std::unique_ptr<Environment> sig(int max_steps) {
  ReachAvoidSigConfig c;
  c.max_steps = max_steps;
  return std::make_unique<ReachAvoidSig>(c);
}
std::unique_ptr<Environment> dubins(int max_steps) {
  ReachAvoidDubinsConfig c;
  c.max_steps = max_steps;
  return std::make_unique<ReachAvoidDubins>(c);
}
EnvFactory quadrotor(IntegratorKind kind) {
  return [kind](int max_steps) {
    QuadrotorConfig c;
    c.max_steps = max_steps;
    c.integrator.kind = kind;
    return std::make_unique<Quadrotor>(c);
  };
}
std::unique_ptr<Environment> pendulum(int max_steps) {
  PendulumConfig c;
  c.max_steps = max_steps;
  return std::make_unique<Pendulum>(c);
}

template <class T, class... A>
SourceFactory source(A... args) {
  return [=] { return std::make_unique<T>(args...); };
}

SourceFactory quadrotor_hj(const std::string& form) {
  return [form]() -> std::unique_ptr<DisturbanceSource> {
    auto* vf = &local(test::quadrotor_level1());
    if (form == "hj") return std::make_unique<HjDisturbance>(HjDisturbance::fixed({1.0, vf}));
    std::vector<HjLevel> levels{{0.5, vf}, {1.0, vf}, {1.5, vf}};
    const auto p = form == "hj_boltzmann" ? boltzmann_probabilities({0.5, 1.0, 1.5}, 1.0)
                                          : std::vector<double>{1.0 / 3, 1.0 / 3, 1.0 / 3};
    return std::make_unique<HjDisturbance>(form, levels, p);
  };
}

std::vector<Case> cases() {
  const auto sig_hj = [] {
    return std::make_unique<SigHjAttacker>(local(test::sig_1v1()), local(test::sig_1v0()));
  };
  const auto dubins_hj = [] { return std::make_unique<DubinsHjAttacker>(local(test::dubins_1v0())); };
  return {
      {"sig_nullptr", sig, {}},
      {"sig_none", sig, source<NoDisturbance>()},
      {"sig_random", sig, source<RandomDisturbance>(std::vector<double>{}, 1.0)},
      {"sig_constant", sig, source<ConstantDisturbance>(std::vector<double>{0.5, -0.5})},
      {"sig_scripted", sig, source<ScriptedAttacker>(kDefaultDestinations, 5.0)},
      {"sig_hj_attacker", sig, sig_hj},
      {"dubins_none", dubins, source<NoDisturbance>()},
      {"dubins_random", dubins, source<RandomDisturbance>(std::vector<double>{}, 1.0)},
      {"dubins_constant", dubins, source<ConstantDisturbance>(std::vector<double>{0.3})},
      {"dubins_scripted", dubins, source<ScriptedAttacker>(kDefaultDestinations, 5.0)},
      {"dubins_hj_attacker", dubins, dubins_hj},
      {"quadrotor_none", quadrotor(IntegratorKind::rk4), source<NoDisturbance>()},
      {"quadrotor_random", quadrotor(IntegratorKind::rk4),
       source<RandomDisturbance>(std::vector<double>{6.36e-3, 6.36e-3, 0.0}, 1.0)},
      {"quadrotor_constant", quadrotor(IntegratorKind::rk4),
       source<ConstantDisturbance>(std::vector<double>{0.003, 0.003, 0.0})},
      {"quadrotor_hj", quadrotor(IntegratorKind::rk4), quadrotor_hj("hj")},
      {"quadrotor_hj_boltzmann", quadrotor(IntegratorKind::rk4), quadrotor_hj("hj_boltzmann")},
      {"quadrotor_hj_uniform", quadrotor(IntegratorKind::rk4), quadrotor_hj("hj_uniform")},
      {"quadrotor_arkode_rk4_hj", quadrotor(IntegratorKind::arkode_rk4), quadrotor_hj("hj")},
      {"quadrotor_arkode_erk_random", quadrotor(IntegratorKind::arkode_erk),
       source<RandomDisturbance>(std::vector<double>{}, 0.5)},
      {"pendulum_nullptr", pendulum, {}},
      {"pendulum_none", pendulum, source<NoDisturbance>()},
      {"pendulum_random", pendulum, source<RandomDisturbance>(std::vector<double>{}, 0.5)},
      {"pendulum_constant", pendulum, source<ConstantDisturbance>(std::vector<double>{0.7})},
  };
}

// An environment with its source and the buffers of a rollout; actions drawn uniformly from the action box.
struct Rollout {
  std::unique_ptr<Environment> env;
  std::unique_ptr<DisturbanceSource> src;
  std::vector<float> obs, action;
  RandomStream episodes, actions;

  Rollout(const Case& c, int max_steps, std::uint64_t seed)
      : env(c.env(max_steps)), src(c.source ? c.source() : nullptr), episodes(RandomStream::for_stream(seed, 3)),
        actions(RandomStream::for_stream(seed, 4)) {
    env->set_disturbance(src.get());
    obs.resize(env->spec().observation.dim());
    action.resize(env->spec().action.dim());
  }
  void reset() { env->reset(episodes, obs); }
  StepResult step() {
    const auto& a = env->spec().action;
    for (int i = 0; i < a.dim(); ++i) action[i] = static_cast<float>(actions.uniform(a.low[i], a.high[i]));
    return env->step(action, obs);
  }
};

class EnvironmentContract : public ::testing::TestWithParam<Case> {};

TEST_P(EnvironmentContract, SpecSizesAreConsistent) {
  const auto env = GetParam().env(10);
  const EnvSpec& s = env->spec();
  EXPECT_FALSE(s.name.empty());
  for (const BoxSpec* b : {&s.observation, &s.action, &s.adversary.state, &s.adversary.disturbance}) {
    EXPECT_GT(b->dim(), 0);
    ASSERT_EQ(b->low.size(), b->names.size());
    ASSERT_EQ(b->high.size(), b->names.size());
    for (int i = 0; i < b->dim(); ++i) EXPECT_LE(b->low[i], b->high[i]) << b->names[i];
  }
  for (int i = 0; i < s.action.dim(); ++i) EXPECT_TRUE(std::isfinite(s.action.low[i]) && std::isfinite(s.action.high[i]));
  EXPECT_EQ(s.adversary.observation_dim, s.observation.dim());
  EXPECT_EQ(s.adversary.task, s.name);
  EXPECT_EQ(s.max_steps, 10);
  EXPECT_GT(s.control_dt, 0.0);
}

TEST_P(EnvironmentContract, OutputsAreFiniteAndInsideTheObservationBox) {
  Rollout r(GetParam(), 100, 1);
  const auto& box = r.env->spec().observation;
  for (int episode = 0; episode < 3; ++episode) {
    r.reset();
    for (int t = 0; t < 100; ++t) {
      const auto res = r.step();
      ASSERT_TRUE(std::isfinite(res.reward));
      for (int i = 0; i < box.dim(); ++i) {
        ASSERT_TRUE(std::isfinite(r.obs[i])) << box.names[i];
        EXPECT_GE(r.obs[i], box.low[i] - 1e-5) << box.names[i];
        EXPECT_LE(r.obs[i], box.high[i] + 1e-5) << box.names[i];
      }
      for (const double x : r.env->state()) ASSERT_TRUE(std::isfinite(x));
      if (res.terminated || res.truncated) break;
    }
  }
}

TEST_P(EnvironmentContract, SameSeedReproducesEpisodesBitForBit) {
  auto record = [&](std::uint64_t seed) {
    Rollout r(GetParam(), 60, seed);
    std::vector<float> trace;
    std::vector<double> rewards;
    for (int episode = 0; episode < 3; ++episode) {
      r.reset();
      trace.insert(trace.end(), r.obs.begin(), r.obs.end());
      for (int t = 0; t < 60; ++t) {
        const auto res = r.step();
        trace.insert(trace.end(), r.obs.begin(), r.obs.end());
        rewards.push_back(res.reward);
        if (res.terminated || res.truncated) break;
      }
    }
    return std::make_pair(trace, rewards);
  };
  const auto a = record(7), b = record(7), c = record(8);
  ASSERT_EQ(a.first.size(), b.first.size());
  EXPECT_EQ(0, std::memcmp(a.first.data(), b.first.data(), a.first.size() * sizeof(float)));
  ASSERT_EQ(a.second.size(), b.second.size());
  EXPECT_EQ(0, std::memcmp(a.second.data(), b.second.data(), a.second.size() * sizeof(double)));
  EXPECT_NE(a.first, c.first) << "another seed gave the same episodes";
}

TEST_P(EnvironmentContract, TruncatesAtTheHorizonAndNeverBothEnds) {
  constexpr int kHorizon = 4;
  Rollout r(GetParam(), kHorizon, 2);
  int truncated = 0;
  for (int episode = 0; episode < 20; ++episode) {
    r.reset();
    for (int t = 1; t <= kHorizon + 1; ++t) {
      ASSERT_LE(t, kHorizon) << "the episode ran past the horizon";
      const auto res = r.step();
      EXPECT_FALSE(res.terminated && res.truncated);
      EXPECT_EQ(r.env->steps(), t);
      if (res.truncated) {
        EXPECT_EQ(t, kHorizon);
        EXPECT_EQ(res.info.outcome, Outcome::time_limit);
        ++truncated;
      }
      if (res.terminated) {
        EXPECT_NE(res.info.outcome, Outcome::time_limit);
      }
      if (!res.terminated && !res.truncated) {
        EXPECT_EQ(res.info.outcome, Outcome::running);
      } else {
        EXPECT_THROW(r.step(), std::logic_error);
        break;
      }
    }
  }
  EXPECT_GT(truncated, 0);
}

TEST_P(EnvironmentContract, ReportsTheSourcesLevel) {
  Rollout r(GetParam(), 10, 3);
  for (int episode = 0; episode < 5; ++episode) {
    r.reset();
    const auto res = r.step();
    if (!r.src || std::isnan(r.src->level())) {
      EXPECT_TRUE(std::isnan(res.info.disturbance_level));
    } else {
      EXPECT_EQ(res.info.disturbance_level, r.src->level());
    }
  }
}

TEST_P(EnvironmentContract, RefusesStepBeforeResetAndWrongBufferSizes) {
  Rollout r(GetParam(), 10, 4);
  EXPECT_THROW(r.step(), std::logic_error);
  r.reset();
  std::vector<float> short_obs(r.obs.size() - 1), long_action(r.action.size() + 1);
  EXPECT_THROW(r.env->step(r.action, short_obs), std::invalid_argument);
  EXPECT_THROW(r.env->step(long_action, r.obs), std::invalid_argument);
}

TEST_P(EnvironmentContract, StepAndResetAllocateNothingAfterWarmUp) {
  Rollout r(GetParam(), 50, 5);
  auto run = [&](int steps) {
    r.reset();
    for (int t = 0; t < steps; ++t) {
      const auto res = r.step();
      if (res.terminated || res.truncated) r.reset();
    }
  };
  run(120);  // warm-up: lazily built per-level systems, first query buffers
  const auto before = test::allocation_count();
  run(300);
  EXPECT_EQ(test::allocation_count() - before, 0u);
}

INSTANTIATE_TEST_SUITE_P(AllEnvironmentsAndSources, EnvironmentContract, ::testing::ValuesIn(cases()),
                         [](const auto& p) { return p.param.name; });

}  // namespace
}  // namespace hjarl::sim
