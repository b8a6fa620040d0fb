// VectorEnvironment against N single environments stepped independently with the same streams (bit for bit,
// across auto-resets), auto-reset bookkeeping against the steps' own sums, truncation and termination at the steps
// a hand computation gives, one value-function query per step for the game attackers, and no allocation.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hjarl/sim/external_disturbance.hpp"
#include "hjarl/sim/vector_environment.hpp"
#include "sim_test_support.hpp"

namespace hjarl::sim {
namespace {

// Counts the queries (and the largest batch) that reach a value function.
class CountingSource final : public hj::ValueFunctionSource {
 public:
  explicit CountingSource(const hj::ValueFunction& vf) : local_(vf) {}
  const hj::ValueFunctionInfo& info() const override { return local_.info(); }
  const hj::Grid& grid() const override { return local_.grid(); }
  void query(std::span<const double> states, const hj::ValueQueryOptions& o, hj::ValueQueryResult& out) override {
    ++queries;
    states_queried += static_cast<std::int64_t>(states.size()) / state_dim();
    local_.query(states, o, out);
  }
  std::int64_t queries = 0, states_queried = 0;

 private:
  hj::LocalValueFunction local_;
};

// Every name answered by a fresh counting source over the test's coarse solves (quadrotor: the level-1 solve).
struct Resolver {
  std::map<std::string, std::shared_ptr<CountingSource>> made;
  ValueFunctionResolver get() {
    return [this](const std::string& name) -> std::shared_ptr<hj::ValueFunctionSource> {
      const hj::ValueFunction* vf = name == "sig_1v1"      ? &test::sig_1v1()
                                    : name == "sig_1v0"    ? &test::sig_1v0()
                                    : name == "dubins_1v0" ? &test::dubins_1v0()
                                    : name == "quadrotor"  ? &test::quadrotor_level1()
                                                           : nullptr;
      if (!vf) return nullptr;
      return made[name] = std::make_shared<CountingSource>(*vf);
    };
  }
};

TaskConfig task_of(const std::string& yaml) {
  return read_task_config(config::load_string(yaml, "test").root().child("task"));
}

const char* kSigHj =
    "task: {name: reach_avoid_sig, seed: 11, env: {max_steps: 40},"
    " disturbance: {kind: hj_attacker, value_function_1v1: sig_1v1, value_function_1v0: sig_1v0}}";
const char* kDubinsHj =
    "task: {name: reach_avoid_dubins, seed: 12, env: {max_steps: 25},"
    " disturbance: {kind: hj_attacker, value_function_1v0: dubins_1v0}}";
const char* kQuadBoltzmann =
    "task: {name: quadrotor, seed: 13, env: {max_steps: 30}, disturbance: {kind: hj_boltzmann, value_function: "
    "quadrotor, shared_value_function: true, levels: [0.5, 1.0, 1.5, 2.0]}}";
const char* kPendulumRandom = "task: {name: pendulum, seed: 14, env: {max_steps: 20}, disturbance: {kind: random, scale: 0.5}}";
const char* kSigExternal = "task: {name: reach_avoid_sig, seed: 15, env: {max_steps: 30}, disturbance: {kind: external}}";

// Actions (and adversary actions) of step t for env i: a fixed function of (t, i), the same for both sides.
float action_value(int t, int i, int j) {
  return static_cast<float>(std::sin(0.37 * t + 1.3 * i + 0.71 * j));
}

struct Single {
  std::unique_ptr<Environment> env;
  std::unique_ptr<DisturbanceSource> src;
  RandomStream rng;
  std::vector<float> obs, act;
  double episode_return = 0.0;
  int length = 0;
};

class VectorMatchesSingles : public ::testing::TestWithParam<const char*> {};

TEST_P(VectorMatchesSingles, BitForBitAcrossAutoResets) {
  const TaskConfig task = task_of(GetParam());
  constexpr int kN = 5, kFirst = 3, kSteps = 90;
  Resolver rv, rs;
  VectorEnvironment venv(task, kN, kFirst, rv.get());
  ValueFunctionCache cache(rs.get());
  std::vector<Single> singles(kN);
  for (int i = 0; i < kN; ++i) {
    auto& s = singles[i];
    s.env = make_environment(task);
    s.src = make_disturbance(task, cache);
    s.env->set_disturbance(s.src.get());
    s.rng = RandomStream::for_stream(task.seed, kFirst + i);
    s.obs.resize(venv.observation_dim());
    s.act.resize(venv.action_dim());
    s.env->reset(s.rng, s.obs);
  }
  venv.reset();
  const int od = venv.observation_dim(), ad = venv.action_dim(), dd = venv.disturbance_dim();
  const auto same = [](std::span<const float> a, std::span<const float> b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
  };
  for (int i = 0; i < kN; ++i) ASSERT_TRUE(same(venv.observations().subspan(i * od, od), singles[i].obs));
  int ended = 0;
  for (int t = 0; t < kSteps; ++t) {
    for (int i = 0; i < kN; ++i) {
      for (int j = 0; j < ad; ++j) venv.actions()[i * ad + j] = singles[i].act[j] = action_value(t, i, j);
      if (!venv.adversary_actions().empty()) {
        std::vector<float> adv(dd);
        for (int j = 0; j < dd; ++j) venv.adversary_actions()[i * dd + j] = adv[j] = action_value(t, i, j + 7);
        static_cast<ExternalDisturbance*>(singles[i].src.get())->set_action(adv);
      }
    }
    venv.step();
    for (int i = 0; i < kN; ++i) {
      auto& s = singles[i];
      const StepResult r = s.env->step(s.act, s.obs);
      s.episode_return += r.reward;
      ++s.length;
      ASSERT_EQ(venv.rewards()[i], static_cast<float>(r.reward)) << "t " << t << " env " << i;
      ASSERT_EQ(venv.terminated()[i], r.terminated);
      ASSERT_EQ(venv.truncated()[i], r.truncated);
      ASSERT_EQ(venv.outcomes()[i], r.info.outcome);
      ASSERT_TRUE(same(venv.final_observations().subspan(i * od, od), s.obs)) << "t " << t << " env " << i;
      if (r.terminated || r.truncated) {
        const EpisodeSummary& e = venv.episodes()[i];
        EXPECT_EQ(e.episode_return, s.episode_return);  // same additions in the same order
        EXPECT_EQ(e.length, s.length);
        EXPECT_EQ(e.outcome, r.info.outcome);
        if (std::isnan(r.info.disturbance_level))
          EXPECT_TRUE(std::isnan(e.disturbance_level));
        else
          EXPECT_EQ(e.disturbance_level, r.info.disturbance_level);
        s.env->reset(s.rng, s.obs);
        s.episode_return = 0.0;
        s.length = 0;
        ++ended;
      }
      ASSERT_TRUE(same(venv.observations().subspan(i * od, od), s.obs)) << "t " << t << " env " << i;
    }
  }
  EXPECT_GT(ended, kN) << "the horizon should have forced several auto-resets";
  EXPECT_EQ(venv.finished_episodes(), ended);
  // Different envs drew different starts (their own streams).
  EXPECT_FALSE(same(venv.observations().subspan(0, od), venv.observations().subspan(od, od)));
}

INSTANTIATE_TEST_SUITE_P(Tasks, VectorMatchesSingles,
                         ::testing::Values(kSigHj, kDubinsHj, kQuadBoltzmann, kPendulumRandom, kSigExternal));

// Runs `steps` steps with the fixed actions of action_value from step `t0`, recording every output.
struct Trace {
  std::vector<float> obs, final_obs, rewards;
  std::vector<std::uint8_t> flags;
  std::vector<double> returns;
  std::vector<int> lengths;
};
Trace run_recorded(VectorEnvironment& venv, int t0, int steps) {
  Trace tr;
  for (int t = t0; t < t0 + steps; ++t) {
    for (std::size_t k = 0; k < venv.actions().size(); ++k) venv.actions()[k] = action_value(t, int(k), 0);
    for (std::size_t k = 0; k < venv.adversary_actions().size(); ++k) venv.adversary_actions()[k] = action_value(t, int(k), 5);
    venv.step();
    tr.obs.insert(tr.obs.end(), venv.observations().begin(), venv.observations().end());
    tr.final_obs.insert(tr.final_obs.end(), venv.final_observations().begin(), venv.final_observations().end());
    tr.rewards.insert(tr.rewards.end(), venv.rewards().begin(), venv.rewards().end());
    for (int i = 0; i < venv.size(); ++i) {
      tr.flags.push_back(static_cast<std::uint8_t>(venv.terminated()[i] + 2 * venv.truncated()[i]));
      if (venv.terminated()[i] || venv.truncated()[i]) {
        tr.returns.push_back(venv.episodes()[i].episode_return);
        tr.lengths.push_back(venv.episodes()[i].length);
      }
    }
  }
  return tr;
}

class VectorSaveRestore : public ::testing::TestWithParam<const char*> {};

TEST_P(VectorSaveRestore, ARestoredCopyContinuesBitForBit) {
  const TaskConfig task = task_of(GetParam());
  Resolver ra, rb;
  VectorEnvironment a(task, 4, 9, ra.get()), b(task, 4, 9, rb.get());
  a.reset();
  (void)run_recorded(a, 0, 57);  // mid-episode for most envs, after some auto-resets
  const VectorEnvironmentState saved = a.save_state();
  std::size_t replayed = 0;
  for (const auto& acts : saved.actions) replayed += acts.size();
  EXPECT_GT(replayed, 0u);
  b.restore_state(saved);
  EXPECT_TRUE(std::equal(a.observations().begin(), a.observations().end(), b.observations().begin()));
  EXPECT_EQ(b.finished_episodes(), a.finished_episodes());
  const Trace ta = run_recorded(a, 57, 60), tb = run_recorded(b, 57, 60);
  EXPECT_EQ(0, std::memcmp(ta.obs.data(), tb.obs.data(), ta.obs.size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(ta.final_obs.data(), tb.final_obs.data(), ta.final_obs.size() * sizeof(float)));
  EXPECT_EQ(ta.rewards, tb.rewards);
  EXPECT_EQ(ta.flags, tb.flags);
  EXPECT_EQ(ta.returns, tb.returns);  // the running returns were rebuilt by the replay
  EXPECT_EQ(ta.lengths, tb.lengths);
  EXPECT_FALSE(ta.returns.empty());
}

INSTANTIATE_TEST_SUITE_P(Tasks, VectorSaveRestore, ::testing::Values(kSigHj, kQuadBoltzmann, kSigExternal, kPendulumRandom));

TEST(VectorEnvironment, RestoreRefusesStatesOfAnotherShape) {
  Resolver r;
  VectorEnvironment a(task_of(kPendulumRandom), 3, 0, r.get());
  EXPECT_THROW((void)a.save_state(), std::logic_error);
  a.reset();
  (void)run_recorded(a, 0, 5);
  auto s = a.save_state();
  VectorEnvironment two(task_of(kPendulumRandom), 2, 0, r.get());
  EXPECT_THROW(two.restore_state(s), std::invalid_argument);
  auto odd = s;
  odd.actions[1].push_back(0.5f);
  odd.actions[1].resize(20 * 1);  // a whole episode (the horizon is 20): cannot be mid-episode
  EXPECT_THROW(a.restore_state(odd), std::invalid_argument);
  VectorEnvironment external(task_of(kSigExternal), 3, 0, r.get());
  EXPECT_THROW(external.restore_state(s), std::invalid_argument);  // no adversary actions in s
  EXPECT_THROW(RandomStream::from_state({0, 0, 0, 0}), std::invalid_argument);
  const RandomStream q(77);
  EXPECT_EQ(RandomStream::from_state(q.state()), q);
}

TEST(VectorEnvironment, GameAttackersQueryEachValueFunctionOncePerStepForAllEnvs) {
  constexpr int kN = 6, kSteps = 50;
  for (const bool batched : {true, false}) {
    Resolver rv;
    VectorEnvironment venv(task_of(kSigHj), kN, 0, rv.get(), VectorOptions{batched});
    venv.reset();
    for (int t = 0; t < kSteps; ++t) venv.step();
    const auto& v1v1 = *rv.made.at("sig_1v1");
    const auto& v1v0 = *rv.made.at("sig_1v0");
    if (batched) {
      EXPECT_EQ(v1v1.queries, kSteps);
      EXPECT_EQ(v1v0.queries, kSteps);
      EXPECT_EQ(v1v1.states_queried, kN * kSteps);
      ASSERT_EQ(venv.query_batches().size(), 2u);
      for (const auto& b : venv.query_batches()) {
        EXPECT_EQ(b->misses(), 0);  // every attacker query was answered from the batch
        EXPECT_GT(b->hits(), 0);
      }
    } else {
      EXPECT_EQ(v1v1.queries, kN * kSteps);  // one per env and step
      EXPECT_TRUE(venv.query_batches().empty());
    }
  }
  Resolver rd;
  VectorEnvironment dubins(task_of(kDubinsHj), kN, 0, rd.get());
  dubins.reset();
  for (int t = 0; t < kSteps; ++t) dubins.step();
  EXPECT_EQ(rd.made.at("dubins_1v0")->queries, kSteps);
  EXPECT_EQ(dubins.query_batches().at(0)->misses(), 0);
}

TEST(VectorEnvironment, QuadrotorHjQueriesOncePerPhysicsStepPerLevelInUse) {
  constexpr int kN = 6, kSteps = 40;
  const char* fixed =
      "task: {name: quadrotor, seed: 21, env: {max_steps: 15}, disturbance: {kind: hj, value_function: quadrotor, "
      "shared_value_function: true, level: 1.0}}";
  std::int64_t physics_steps = 0;
  for (const bool batched : {true, false}) {
    Resolver rv;
    VectorEnvironment venv(task_of(fixed), kN, 0, rv.get(), VectorOptions{batched});
    venv.reset();
    for (int t = 0; t < kSteps; ++t) {
      for (std::size_t k = 0; k < venv.actions().size(); ++k) venv.actions()[k] = -0.11f + 0.05f * action_value(t, int(k), 1);
      venv.step();
    }
    const auto& vf = *rv.made.at("quadrotor");
    if (batched) {
      physics_steps = vf.states_queried;  // one state per env and physics step
      // Two physics steps per control step: two queries per step, one only when every env crashed on the first.
      EXPECT_LE(vf.queries, 2 * kSteps);
      EXPECT_GE(vf.queries, kSteps);
      EXPECT_GE(physics_steps, kN * kSteps);
      ASSERT_EQ(venv.level_batches().size(), 1u);
      EXPECT_EQ(venv.level_batches()[0]->misses(), 0);
      EXPECT_EQ(venv.level_batches()[0]->hits(), physics_steps);
    } else {
      EXPECT_TRUE(venv.level_batches().empty());
      EXPECT_EQ(vf.queries, vf.states_queried);  // one query per env and physics step
      EXPECT_EQ(vf.states_queried, physics_steps);  // the same physics either way
    }
  }
  // hj_boltzmann over 4 levels of one shared solve: one batch per level, at most 4 queries per physics step.
  Resolver rb;
  VectorEnvironment venv(task_of(kQuadBoltzmann), kN, 0, rb.get());
  venv.reset();
  for (int t = 0; t < kSteps; ++t) venv.step();
  ASSERT_EQ(venv.level_batches().size(), 4u);
  std::int64_t hits = 0;
  for (const auto& b : venv.level_batches()) {
    EXPECT_EQ(b->misses(), 0);
    hits += b->hits();
  }
  EXPECT_EQ(hits, rb.made.at("quadrotor")->states_queried);
  EXPECT_LE(rb.made.at("quadrotor")->queries, 4 * 2 * kSteps);
}

TEST(VectorEnvironment, PendulumTruncatesEveryEnvAtTheHorizonAndNeverTerminates) {
  Resolver rv;
  constexpr int kN = 4, kHorizon = 7, kSteps = 30;
  VectorEnvironment venv(task_of("task: {name: pendulum, env: {max_steps: 7}}"), kN, 0, rv.get());
  venv.reset();
  for (int t = 1; t <= kSteps; ++t) {
    venv.step();
    for (int i = 0; i < kN; ++i) {
      EXPECT_FALSE(venv.terminated()[i]);
      EXPECT_EQ(venv.truncated()[i], t % kHorizon == 0) << t;
      if (t % kHorizon == 0) {
        EXPECT_EQ(venv.episodes()[i].length, kHorizon);
        EXPECT_EQ(venv.episodes()[i].outcome, Outcome::time_limit);
        EXPECT_EQ(venv.outcomes()[i], Outcome::time_limit);
      } else {
        EXPECT_EQ(venv.outcomes()[i], Outcome::running);
      }
    }
  }
  EXPECT_EQ(venv.finished_episodes(), kN * (kSteps / kHorizon));
}

TEST(VectorEnvironment, ScriptedAttackersArriveAtTheHandComputedStepWithTheHandComputedReturn) {
  // Attacker i at (x_i, 0.2) runs +x at vA = 1 (dt 0.005) into the destination x >= 0.6; the defender stands
  // still at (-0.9, -0.9) (zero action). Arrival after k_i = ceil((0.6 - x_i) / 0.005) steps; the return is
  // -sum_k |pA(k) - pD| - 200.
  Resolver rv;
  constexpr int kN = 3;
  VectorEnvironment venv(task_of("task: {name: reach_avoid_sig, disturbance: {kind: scripted}}"), kN, 0, rv.get());
  venv.reset();
  std::vector<float> scratch(4);
  std::vector<int> expected_steps(kN);
  std::vector<double> expected_return(kN, 0.0);
  for (int i = 0; i < kN; ++i) {
    const double x0 = 0.4979 - 0.0123 * i;
    venv.env(i).set_state(std::vector<double>{x0, 0.2, -0.9, -0.9}, scratch);
    expected_steps[i] = static_cast<int>(std::ceil((0.6 - x0) / 0.005));
    for (int k = 1; k <= expected_steps[i]; ++k) expected_return[i] -= std::hypot(x0 + 0.005 * k + 0.9, 0.2 + 0.9);
    expected_return[i] -= 200.0;
  }
  std::fill(venv.actions().begin(), venv.actions().end(), 0.0f);
  std::vector<bool> seen(kN, false);
  for (int t = 1; t <= 40; ++t) {
    venv.step();
    for (int i = 0; i < kN; ++i) {
      if (seen[i]) continue;
      ASSERT_FALSE(venv.truncated()[i]);
      ASSERT_EQ(bool(venv.terminated()[i]), t == expected_steps[i]) << "env " << i << " step " << t;
      if (venv.terminated()[i]) {
        seen[i] = true;
        EXPECT_EQ(venv.outcomes()[i], Outcome::attacker_arrived);
        EXPECT_EQ(venv.episodes()[i].length, expected_steps[i]);
        EXPECT_NEAR(venv.episodes()[i].episode_return, expected_return[i], 1e-9);
        // The final observation is the arrival state; the current one a fresh start outside the destination.
        EXPECT_GE(venv.final_observations()[i * 4], 0.6f);
        EXPECT_NE(venv.observations()[i * 4], venv.final_observations()[i * 4]);
      }
    }
  }
  for (int i = 0; i < kN; ++i) EXPECT_TRUE(seen[i]) << i;
}

TEST(VectorEnvironment, RefusesStepBeforeResetAndBadSizes) {
  Resolver rv;
  EXPECT_THROW(VectorEnvironment(task_of(kPendulumRandom), 0, 0, rv.get()), std::invalid_argument);
  VectorEnvironment venv(task_of(kPendulumRandom), 2, 0, rv.get());
  EXPECT_THROW(venv.step(), std::logic_error);
  EXPECT_EQ(venv.actions().size(), 2u);
  EXPECT_EQ(venv.observations().size(), 6u);
  EXPECT_TRUE(venv.adversary_actions().empty());
}

TEST(VectorEnvironment, StepAllocatesNothingAfterWarmUp) {
  for (const char* yaml : {kSigHj, kDubinsHj, kQuadBoltzmann, kSigExternal}) {
    SCOPED_TRACE(yaml);
    Resolver rv;
    VectorEnvironment venv(task_of(yaml), 8, 0, rv.get());
    venv.reset();
    auto run = [&](int steps) {
      for (int t = 0; t < steps; ++t) {
        for (std::size_t k = 0; k < venv.actions().size(); ++k) venv.actions()[k] = action_value(t, int(k), 0);
        for (std::size_t k = 0; k < venv.adversary_actions().size(); ++k)
          venv.adversary_actions()[k] = action_value(t, int(k), 3);
        venv.step();
      }
    };
    run(80);  // warm-up: query buffers, lazily built per-level systems; several auto-resets
    const auto before = test::allocation_count();
    run(150);
    EXPECT_EQ(test::allocation_count() - before, 0u);
  }
}

}  // namespace
}  // namespace hjarl::sim
