// The SIG game's training options. The HJ-informed start distribution (boundary_starts) against the value function
// it samples from: a hand-written value whose band |V| < b is a known slab (so the expected mixture is computed by
// hand, not by the sampler's code), the coarse sig_1v1 solve checked through an independent interpolation, the
// fallback after max_draws, the configuration's checks. The distance term of the reward (weight, potential-based
// shaping telescoping to w d_0). The circle action set (full speed along a / |a|).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hjarl/sim/basic_disturbances.hpp"
#include "hjarl/sim/reach_avoid_sig.hpp"
#include "hjarl/sim/task_config.hpp"
#include "sim_test_support.hpp"

namespace hjarl::sim {
namespace {

// V(xA, yA, xD, yD) = offset + xA (values only), or a constant; counts the queries and states asked.
class SlabValue final : public hj::ValueFunctionSource {
 public:
  explicit SlabValue(double offset, bool constant = false) : offset_(offset), constant_(constant) {
    info_.name = "slab";
    grid_ = hj::Grid(hj::GridSpec{{-1, -1, -1, -1}, {1, 1, 1, 1}, {3, 3, 3, 3}, {}});
  }
  const hj::ValueFunctionInfo& info() const override { return info_; }
  const hj::Grid& grid() const override { return grid_; }
  void query(std::span<const double> states, const hj::ValueQueryOptions&, hj::ValueQueryResult& out) override {
    const std::size_t n = states.size() / 4;
    ++queries;
    states_asked += static_cast<std::int64_t>(n);
    out.state_dim = 4;
    out.values.resize(n);
    out.gradients.assign(4 * n, 0.0f);
    out.in_bounds.assign(n, 1);
    for (std::size_t k = 0; k < n; ++k)
      out.values[k] = static_cast<float>(constant_ ? offset_ : offset_ + states[4 * k]);
  }
  std::int64_t queries = 0, states_asked = 0;

 private:
  double offset_;
  bool constant_;
  hj::ValueFunctionInfo info_;
  hj::Grid grid_;
};

bool valid_start(const ReachAvoidSigConfig& c, std::span<const double> s) {
  for (int i = 0; i < 4; ++i)
    if (std::fabs(s[i]) > c.spawn_half_width) return false;
  return !in_destination(c.destinations, s[0], s[1]) && std::hypot(s[0] - s[2], s[1] - s[3]) >= c.capture_radius;
}

TEST(SigBoundaryStarts, MixtureMatchesTheHandComputedProbabilityOfTheBand) {
  // V = xA - 0.3, band 0.05: near the boundary means xA in (0.25, 0.35), a slab clear of the destination's
  // x-range [0.6, 0.8]. Uniform starts: xA uniform over the square minus the destination, so
  // p0 = P(|V| < 0.05) = (0.1 x 1.98) / (1.98^2 - 0.2^2); with fraction f the mixture gives f + (1 - f) p0.
  ReachAvoidSigConfig c;
  c.boundary_starts.fraction = 0.5;
  c.boundary_starts.band = 0.05;
  ReachAvoidSig env(c);
  SlabValue v(-0.3);
  env.set_start_value_function(&v);
  RandomStream rng(2024);
  std::vector<float> obs(4);
  const int n = 20000;
  int near = 0;
  std::vector<int> bins(5, 0);  // xA of the near starts, over the band in 5 equal bins
  double yA = 0, xD = 0, yD = 0;
  for (int k = 0; k < n; ++k) {
    env.reset(rng, obs);
    const auto s = env.state();
    ASSERT_TRUE(valid_start(c, s)) << "start " << k;
    EXPECT_EQ(obs[0], static_cast<float>(s[0]));
    if (std::fabs(s[0] - 0.3) < 0.05) {
      ++near;
      ++bins[static_cast<std::size_t>(std::min(4.0, std::floor((s[0] - 0.25) / 0.02)))];
      yA += s[1];
      xD += s[2];
      yD += s[3];
    }
  }
  const double p0 = 0.1 * 1.98 / (1.98 * 1.98 - 0.04);
  const double expected = 0.5 + 0.5 * p0;
  const double sd = std::sqrt(expected * (1 - expected) / n);
  EXPECT_NEAR(static_cast<double>(near) / n, expected, 4 * sd);
  EXPECT_EQ(env.boundary_start_misses(), 0);
  EXPECT_NEAR(static_cast<double>(env.boundary_starts()) / n, 0.5, 4 * std::sqrt(0.25 / n));
  // Inside the band the start is the uniform one conditioned on the band: xA flat over it, the other
  // coordinates centred (uniform on [-0.99, 0.99], sd 0.57 each).
  for (int b : bins) EXPECT_NEAR(static_cast<double>(b) / near, 0.2, 0.03);
  const double sd_mean = 0.57 / std::sqrt(static_cast<double>(near));
  EXPECT_NEAR(yA / near, 0.0, 4 * sd_mean);
  EXPECT_NEAR(xD / near, 0.0, 4 * sd_mean);
  EXPECT_NEAR(yD / near, 0.0, 4 * sd_mean);
  // One query per batch of candidates: about 1 / p0 = 20 candidates per boundary start, under 2 batches.
  EXPECT_LT(static_cast<double>(v.queries), 2.0 * env.boundary_starts());
}

TEST(SigBoundaryStarts, EveryBoundaryStartOfTheSolvedGameLiesInTheBand) {
  // Through the task config and make_environment, as a training run builds it; each start checked against an
  // interpolation of its own.
  const auto task = read_task_config(
      config::load_string("task: {name: reach_avoid_sig, seed: 3, env: {boundary_starts: {fraction: 1.0, band: 0.04, "
                          "value_function: sig_1v1}}}",
                          "test")
          .root()
          .child("task"));
  EXPECT_EQ(start_value_function_names(task), std::vector<std::string>{"sig_1v1"});
  ValueFunctionCache cache([](const std::string& name) -> std::shared_ptr<hj::ValueFunctionSource> {
    return name == "sig_1v1" ? std::make_shared<hj::LocalValueFunction>(test::sig_1v1()) : nullptr;
  });
  auto env = make_environment(task, cache);
  hj::LocalValueFunction check(test::sig_1v1());
  hj::ValueQueryResult r;
  RandomStream rng(9);
  std::vector<float> obs(4);
  int attacker_wins = 0;
  const auto& c = std::get<ReachAvoidSigConfig>(task.env);
  for (int k = 0; k < 300; ++k) {
    env->reset(rng, obs);
    ASSERT_TRUE(valid_start(c, env->state()));
    check.query(env->state(), {}, r);
    EXPECT_LT(std::fabs(r.values[0]), 0.04) << "start " << k;
    attacker_wins += r.values[0] < 0;
  }
  // Both sides of the boundary are sampled.
  EXPECT_GT(attacker_wins, 30);
  EXPECT_LT(attacker_wins, 270);
  EXPECT_EQ(static_cast<ReachAvoidSig&>(*env).boundary_start_misses(), 0);
}

TEST(SigBoundaryStarts, DefenderSideKeepsOnlyTheDefendersHalfOfTheBand) {
  // V = xA - 0.3 with side: defender and fraction 1: every start has xA in [0.3, 0.35), spread evenly over it.
  ReachAvoidSigConfig c;
  c.boundary_starts.fraction = 1.0;
  c.boundary_starts.defender_side = true;
  ReachAvoidSig env(c);
  SlabValue v(-0.3);
  env.set_start_value_function(&v);
  RandomStream rng(31);
  std::vector<float> obs(4);
  double sum = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    env.reset(rng, obs);
    ASSERT_GE(env.state()[0], 0.3);
    ASSERT_LT(env.state()[0], 0.35);
    sum += env.state()[0];
  }
  EXPECT_NEAR(sum / n, 0.325, 4 * 0.05 / std::sqrt(12.0 * n));
}

TEST(SigBoundaryStarts, WithoutAHitTheLastCandidateIsTakenAndCounted) {
  ReachAvoidSigConfig c;
  c.boundary_starts.fraction = 1.0;
  c.boundary_starts.max_draws = 40;  // one full batch of 32 and one of 8
  ReachAvoidSig env(c);
  SlabValue never(1.0, /*constant=*/true);
  env.set_start_value_function(&never);
  RandomStream rng(1);
  std::vector<float> obs(4);
  env.reset(rng, obs);
  EXPECT_TRUE(valid_start(c, env.state()));
  EXPECT_EQ(env.boundary_start_misses(), 1);
  EXPECT_EQ(never.queries, 2);
  EXPECT_EQ(never.states_asked, 40);
}

TEST(SigBoundaryStarts, OffByDefaultAndLeavesTheUniformStartsUnchanged) {
  ReachAvoidSigConfig off;
  EXPECT_FALSE(off.boundary_starts.enabled());
  ReachAvoidSig a(off), b(off);
  SlabValue v(-0.3);
  b.set_start_value_function(&v);  // a value function alone changes nothing
  RandomStream ra(77), rb(77);
  std::vector<float> obs(4);
  for (int k = 0; k < 50; ++k) {
    a.reset(ra, obs);
    b.reset(rb, obs);
    for (int i = 0; i < 4; ++i) ASSERT_EQ(a.state()[i], b.state()[i]);
  }
  EXPECT_EQ(v.queries, 0);
}

TEST(SigBoundaryStarts, MissingValueFunctionAndBadKeysAreErrors) {
  ReachAvoidSigConfig c;
  c.boundary_starts.fraction = 0.3;
  ReachAvoidSig env(c);
  RandomStream rng(1);
  std::vector<float> obs(4);
  EXPECT_THROW(env.reset(rng, obs), std::logic_error);
  const auto read = [](const std::string& env_yaml) {
    return read_task_config(
        config::load_string("task: {name: reach_avoid_sig, env: " + env_yaml + "}", "test").root().child("task"));
  };
  EXPECT_THROW(read("{boundary_starts: {fraction: 1.5}}"), config::ConfigError);
  EXPECT_THROW(read("{boundary_starts: {band: 0}}"), config::ConfigError);
  EXPECT_THROW(read("{boundary_starts: {fractoin: 0.5}}"), config::ConfigError);
  EXPECT_THROW(read("{distance_reward_weight: -1}"), config::ConfigError);
  EXPECT_THROW(read("{boundary_starts: {side: attacker}}"), config::ConfigError);
  const auto t = read("{boundary_starts: {fraction: 0.25, band: 0.1, side: defender, max_draws: 64}, "
                      "distance_reward_weight: 0.5}");
  const auto& s = std::get<ReachAvoidSigConfig>(t.env);
  EXPECT_EQ(s.boundary_starts.fraction, 0.25);
  EXPECT_EQ(s.boundary_starts.band, 0.1);
  EXPECT_EQ(s.boundary_starts.max_draws, 64);
  EXPECT_TRUE(s.boundary_starts.defender_side);
  EXPECT_EQ(s.boundary_starts.value_function, "sig_1v1");
  EXPECT_EQ(s.distance_reward_weight, 0.5);
  struct TwoD final : hj::ValueFunctionSource {
    hj::ValueFunctionInfo i;
    hj::Grid g{hj::GridSpec{{-1, -1}, {1, 1}, {3, 3}, {}}};
    const hj::ValueFunctionInfo& info() const override { return i; }
    const hj::Grid& grid() const override { return g; }
    void query(std::span<const double>, const hj::ValueQueryOptions&, hj::ValueQueryResult&) override {}
  } two_d;
  EXPECT_THROW(env.set_start_value_function(&two_d), std::invalid_argument);
}

TEST(SigReward, DistanceTermIsScaledByItsWeight) {
  for (const double w : {1.0, 0.25, 0.0}) {
    ReachAvoidSigConfig c;
    c.distance_reward_weight = w;
    ReachAvoidSig env(c);
    NoDisturbance none;
    env.set_disturbance(&none);
    RandomStream rng(5);
    std::vector<float> obs(4);
    env.reset(rng, obs);
    const std::vector<double> s{-0.9, -0.9, 0.0, 0.0};
    env.set_state(s, obs);
    const float a[2] = {0.0f, 0.0f};
    const auto r = env.step(a, obs);
    EXPECT_NEAR(r.reward, -w * std::hypot(0.9, 0.9), 1e-12);
  }
}

}  // namespace
}  // namespace hjarl::sim

namespace hjarl::sim {
namespace {

TEST(SigReward, PotentialShapingTelescopesToTheFirstDistance) {
  // Phi = -w d with Phi(terminal) = 0: the discounted sum of the shaping terms of an episode is w d_0 whatever
  // the path (Ng et al. 1999), here a defender closing in on a standing attacker along a bent path until capture.
  ReachAvoidSigConfig c;
  c.distance_potential = true;
  c.distance_reward_weight = 40.0;
  c.shaping_gamma = 0.97;
  ReachAvoidSig env(c);
  NoDisturbance none;
  env.set_disturbance(&none);
  RandomStream rng(5);
  std::vector<float> obs(4);
  env.reset(rng, obs);
  const std::vector<double> s{-0.6, -0.7, 0.1, 0.2};
  env.set_state(s, obs);
  const double d0 = std::hypot(0.7, 0.9);
  double sum = 0.0, discount = 1.0;
  for (int t = 0;; ++t) {
    const auto x = env.state();
    const double dx = x[0] - x[2], dy = x[1] - x[3], n = std::hypot(dx, dy);
    const float a[2] = {static_cast<float>(dx / n + (t % 3 == 0 ? 0.4 : -0.2)), static_cast<float>(dy / n)};
    const auto r = env.step(a, obs);
    sum += discount * (r.reward - (r.info.outcome == Outcome::captured ? c.capture_reward : 0.0));
    discount *= c.shaping_gamma;
    if (r.terminated || r.truncated) {
      ASSERT_EQ(r.info.outcome, Outcome::captured);
      break;
    }
  }
  EXPECT_NEAR(sum, c.distance_reward_weight * d0, 1e-9);
  const auto t = read_task_config(config::load_string(
      "task: {name: reach_avoid_sig, env: {distance_reward: potential, shaping_gamma: 0.95}}", "test").root().child("task"));
  EXPECT_TRUE(std::get<ReachAvoidSigConfig>(t.env).distance_potential);
  EXPECT_EQ(std::get<ReachAvoidSigConfig>(t.env).shaping_gamma, 0.95);
}

}  // namespace
}  // namespace hjarl::sim

namespace hjarl::sim {
namespace {

TEST(SigGame, CircleActionsRunAtFullSpeedAlongTheActionsDirection) {
  const auto t = read_task_config(
      config::load_string("task: {name: reach_avoid_sig, env: {defender_action: circle}}", "test").root().child("task"));
  const auto& c = std::get<ReachAvoidSigConfig>(t.env);
  ASSERT_TRUE(c.defender_circle);
  ASSERT_FALSE(c.defender_box);
  ReachAvoidSig env(c);
  NoDisturbance none;
  env.set_disturbance(&none);
  RandomStream rng(5);
  std::vector<float> obs(4);
  const std::vector<double> s{-0.9, -0.9, 0.0, 0.0};
  // Inside the disk, on it and far outside: the same full-speed step along the direction; zero stands still.
  for (const float scale : {0.05f, 1.0f, 7.0f, 0.0f}) {
    env.reset(rng, obs);
    env.set_state(s, obs);
    const float a[2] = {0.6f * scale, -0.8f * scale};
    env.step(a, obs);
    const double n = scale == 0.0f ? 1.0 : std::hypot(double(a[0]), double(a[1]));
    EXPECT_NEAR(env.state()[2], 1.5 * 0.005 * a[0] / n, 1e-12) << scale;
    EXPECT_NEAR(env.state()[3], 1.5 * 0.005 * a[1] / n, 1e-12) << scale;
  }
}

}  // namespace
}  // namespace hjarl::sim

namespace hjarl::sim {
namespace {

// Records what the adversary is shown and stands still.
class RecordingAttacker final : public DisturbanceSource {
 public:
  const std::string& name() const override { return name_; }
  void bind(const DisturbanceSpec& spec) override { observation_dim = spec.observation_dim; }
  void reset(RandomStream&) override {}
  void disturbance(const DisturbanceQuery& q, std::span<double> d) override {
    seen.assign(q.observation.begin(), q.observation.end());
    d[0] = d[1] = 0.0;
  }
  int observation_dim = -1;
  std::vector<float> seen;

 private:
  std::string name_ = "recording";
};

TEST(SigObservation, RelativeAppendsTheHandComputedGeometry) {
  const auto t = read_task_config(
      config::load_string("task: {name: reach_avoid_sig, env: {observation: relative}}", "test").root().child("task"));
  const auto& c = std::get<ReachAvoidSigConfig>(t.env);
  ASSERT_TRUE(c.relative_observation);
  ReachAvoidSig env(c);
  ASSERT_EQ(env.spec().observation.dim(), 13);
  EXPECT_EQ(env.spec().observation.names,
            (std::vector<std::string>{"xA", "yA", "xD", "yD", "dx_AD", "dy_AD", "d_AD", "dx_A0", "dy_A0", "d_A0", "dx_D0",
                                      "dy_D0", "d_D0"}));
  RecordingAttacker attacker;
  env.set_disturbance(&attacker);
  EXPECT_EQ(attacker.observation_dim, 4);
  RandomStream rng(3);
  std::vector<float> obs(13);
  env.reset(rng, obs);
  // Attacker (0.2, -0.4), defender (-0.5, 0.3); the destination [0.6, 0.8] x [0.1, 0.3] has its centre at (0.7, 0.2).
  env.set_state(std::vector<double>{0.2, -0.4, -0.5, 0.3}, obs);
  const std::vector<double> expected{0.2,  -0.4, -0.5, 0.3,  0.7,  -0.7, 0.98994949366, -0.5,
                                     -0.6, 0.78102496759, -1.2, 0.1, 1.20415945788};
  for (int i = 0; i < 13; ++i) EXPECT_NEAR(obs[i], expected[i], 1e-6) << env.spec().observation.names[i];
  // One step at (0.6, 0.8) (on the unit disk): the defender moves 1.5 x 0.005 x (0.6, 0.8) = (0.0045, 0.006) to
  // (-0.4955, 0.306); the attacker stands.
  const float a[2] = {0.6f, 0.8f};
  env.step(a, obs);
  const std::vector<double> after{0.2,  -0.4, -0.4955, 0.306, 0.6955, -0.706, std::sqrt(0.6955 * 0.6955 + 0.706 * 0.706),
                                  -0.5, -0.6, 0.78102496759, -1.1955, 0.106, std::sqrt(1.1955 * 1.1955 + 0.106 * 0.106)};
  for (int i = 0; i < 13; ++i) EXPECT_NEAR(obs[i], after[i], 1e-6) << env.spec().observation.names[i];
  // The adversary still reads the state (xA, yA, xD, yD) of the step it acts in.
  EXPECT_EQ(attacker.seen, (std::vector<float>{0.2f, -0.4f, -0.5f, 0.3f}));
  // The free function the evaluation uses (critic maps) agrees with the environment.
  std::vector<float> direct(13);
  sig_observation(c, env.state(), direct);
  EXPECT_EQ(direct, obs);
  // Every entry lies in the observation box.
  for (int i = 0; i < 13; ++i) {
    EXPECT_GE(obs[i], env.spec().observation.low[i]);
    EXPECT_LE(obs[i], env.spec().observation.high[i]);
  }
}

TEST(SigObservation, OneBlockPerDestinationAndPositionsByDefault) {
  ReachAvoidSigConfig c;
  EXPECT_FALSE(c.relative_observation);
  EXPECT_EQ(sig_observation_dim(c), 4);
  EXPECT_EQ(ReachAvoidSig(c).spec().observation.names, (std::vector<std::string>{"xA", "yA", "xD", "yD"}));
  c.relative_observation = true;
  c.destinations = {{0.6, 0.8, 0.1, 0.3}, {-0.8, -0.4, 0.5, 0.9}};  // the second centred at (-0.6, 0.7)
  ASSERT_EQ(sig_observation_dim(c), 19);
  ReachAvoidSig env(c);
  EXPECT_EQ(env.spec().observation.names[13], "dx_A1");
  EXPECT_EQ(env.spec().observation.names[18], "d_D1");
  std::vector<float> obs(19);
  sig_observation(c, std::vector<double>{0.0, 0.0, 0.3, -0.1}, obs);
  const std::vector<double> second{0.6, -0.7, std::sqrt(0.85), 0.9, -0.8, std::sqrt(1.45)};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(obs[13 + i], second[i], 1e-6) << i;
  std::vector<float> wrong(13);
  EXPECT_THROW(sig_observation(c, std::vector<double>{0.0, 0.0, 0.3, -0.1}, wrong), std::invalid_argument);
  RandomStream rng(1);
  EXPECT_THROW(env.reset(rng, wrong), std::invalid_argument);
}

TEST(SigObservation, RelativeStepAllocatesNothing) {
  ReachAvoidSigConfig c;
  c.relative_observation = true;
  ReachAvoidSig env(c);
  NoDisturbance none;
  env.set_disturbance(&none);
  RandomStream rng(8);
  std::vector<float> obs(13);
  const float a[2] = {0.3f, -0.2f};
  const auto run = [&](int episodes) {
    for (int e = 0; e < episodes; ++e) {
      env.reset(rng, obs);
      for (int t = 0; t < 50; ++t)
        if (const auto r = env.step(a, obs); r.terminated || r.truncated) break;
    }
  };
  run(2);
  const auto before = test::allocation_count();
  run(20);
  EXPECT_EQ(test::allocation_count() - before, 0u);
}

TEST(SigObservation, UnknownObservationIsAnErrorNamingTheKey) {
  try {
    read_task_config(
        config::load_string("task: {name: reach_avoid_sig, env: {observation: relativ}}", "test").root().child("task"));
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("task.env.observation"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("relative"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hjarl::sim
