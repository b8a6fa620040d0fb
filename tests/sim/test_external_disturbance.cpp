// ExternalDisturbance, the hook of learned adversaries: the caller's action is applied, scaled to the task's
// disturbance bound and clipped (per axis to [-1, 1], then by the environment onto its own set), held over the
// control step, and the adversary is shown the environment's observation.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hjarl/sim/basic_disturbances.hpp"
#include "hjarl/sim/external_disturbance.hpp"
#include "hjarl/sim/pendulum.hpp"
#include "hjarl/sim/quadrotor.hpp"
#include "hjarl/sim/reach_avoid_dubins.hpp"
#include "hjarl/sim/reach_avoid_sig.hpp"
#include "hjarl/sim/vector_environment.hpp"

namespace hjarl::sim {
namespace {

void set(ExternalDisturbance& d, std::vector<float> a) { d.set_action(a); }

TEST(ExternalDisturbance, SigAttackerVelocityIsTheActionTimesItsSpeedClippedOntoTheDisk) {
  ReachAvoidSig env;
  ExternalDisturbance adv;
  env.set_disturbance(&adv);
  std::vector<float> obs(4);
  RandomStream rng(1);
  const float zero[2] = {0.0f, 0.0f};
  struct Case {
    std::vector<float> a;
    double vx, vy;
  };
  const double r = 1.0 / std::sqrt(2.0);
  for (const Case& c : {Case{{0.5f, -0.25f}, 0.5, -0.25}, Case{{1.0f, 1.0f}, r, r}, Case{{3.0f, -7.0f}, r, -r},
                        Case{{NAN, 0.5f}, 0.0, 0.5}, Case{{0.0f, 0.0f}, 0.0, 0.0}}) {
    env.reset(rng, obs);
    env.set_state(std::vector<double>{-0.5, -0.5, 0.5, 0.5}, obs);
    set(adv, c.a);
    env.step(zero, obs);
    EXPECT_NEAR(env.last_attacker_velocity()[0], c.vx, 1e-15) << c.a[0] << ", " << c.a[1];
    EXPECT_NEAR(env.last_attacker_velocity()[1], c.vy, 1e-15);
    EXPECT_NEAR(env.state()[0], -0.5 + c.vx * 0.005, 1e-15);  // vA = 1, dt = 0.005
    EXPECT_NEAR(env.state()[1], -0.5 + c.vy * 0.005, 1e-15);
  }
}

TEST(ExternalDisturbance, DubinsAttackerTurnRateIsTheActionTimesItsMaximum) {
  ReachAvoidDubinsConfig c;
  c.attacker_max_turn = 0.8;
  ReachAvoidDubins env(c);
  ExternalDisturbance adv;
  env.set_disturbance(&adv);
  std::vector<float> obs(6);
  RandomStream rng(2);
  const float zero[1] = {0.0f};
  env.reset(rng, obs);
  for (const auto& [a, w] : {std::pair{0.5f, 0.4}, std::pair{-1.0f, -0.8}, std::pair{2.5f, 0.8}}) {
    env.set_state(std::vector<double>{-0.5, -0.5, 0.0, 0.5, 0.5, 0.0}, obs);
    set(adv, {a});
    env.step(zero, obs);
    EXPECT_DOUBLE_EQ(env.last_attacker_turn(), w);
    EXPECT_NEAR(env.state()[2], w * 0.05, 1e-15);  // heading after one 20 Hz step
  }
}

TEST(ExternalDisturbance, QuadrotorTorqueIsTheActionTimesTheBoundHeldOverBothPhysicsSteps) {
  Quadrotor env;  // bound (1.06e-2, 1.06e-2, 2.86e-4), yaw masked
  ExternalDisturbance adv;
  env.set_disturbance(&adv);
  std::vector<float> obs(17);
  RandomStream rng(3);
  env.reset(rng, obs);
  set(adv, {1.0f, -0.5f, 1.0f});
  const std::vector<float> hover(4, -0.11f);
  env.step(hover, obs);
  EXPECT_EQ(env.last_disturbance()[0], 1.06e-2);
  EXPECT_EQ(env.last_disturbance()[1], -0.5 * 1.06e-2);
  EXPECT_EQ(env.last_disturbance()[2], 0.0);
}

TEST(ExternalDisturbance, PendulumMatchesTheConstantDisturbanceOfTheScaledActionBitForBit) {
  // Independent path: ConstantDisturbance of a x bound must give the same trajectory.
  const float a = 0.3f;
  Pendulum p1, p2;
  ExternalDisturbance adv;
  ConstantDisturbance constant({static_cast<double>(a) * 2.0});  // bound 2 (the default)
  p1.set_disturbance(&adv);
  p2.set_disturbance(&constant);
  std::vector<float> o1(3), o2(3);
  RandomStream r1(4), r2(4);
  p1.reset(r1, o1);
  p2.reset(r2, o2);
  set(adv, {a});
  for (int t = 0; t < 50; ++t) {
    const float u[1] = {static_cast<float>(std::sin(0.3 * t))};
    const std::vector<float> before = o1;
    const auto s1 = p1.step(u, o1);
    const auto s2 = p2.step(u, o2);
    EXPECT_EQ(s1.reward, s2.reward);
    ASSERT_EQ(o1, o2) << t;
    EXPECT_EQ(std::vector<float>(adv.last_observation().begin(), adv.last_observation().end()), before)
        << "the adversary reads the observation the step starts from";
  }
}

TEST(ExternalDisturbance, RefusesActionsOfTheWrongSizeOrBeforeBinding) {
  ExternalDisturbance adv;
  EXPECT_THROW(set(adv, {0.1f}), std::invalid_argument);  // not bound yet
  ReachAvoidSig env;
  env.set_disturbance(&adv);
  EXPECT_EQ(adv.dim(), 2);
  EXPECT_THROW(set(adv, {0.1f}), std::invalid_argument);
  EXPECT_THROW(set(adv, {0.1f, 0.2f, 0.3f}), std::invalid_argument);
  EXPECT_NO_THROW(set(adv, {0.1f, 0.2f}));
}

TEST(ExternalDisturbance, VectorEnvironmentRoutesEachEnvsRowOfAdversaryActions) {
  const auto task = read_task_config(
      config::load_string("task: {name: reach_avoid_sig, disturbance: {kind: external}}", "test").root().child("task"));
  VectorEnvironment venv(task, 3, 0, [](const std::string&) { return nullptr; });
  ASSERT_EQ(venv.adversary_actions().size(), 6u);
  venv.reset();
  const std::vector<float> before(venv.observations().begin(), venv.observations().end());
  const float a[6] = {0.1f, 0.2f, -0.3f, 0.4f, 0.5f, -0.6f};
  std::copy(a, a + 6, venv.adversary_actions().begin());
  venv.step();
  for (int i = 0; i < 3; ++i) {
    const auto v = static_cast<ReachAvoidSig&>(venv.env(i)).last_attacker_velocity();
    EXPECT_EQ(v[0], double(a[2 * i])) << i;  // vA = 1, inside the disk: no clipping
    EXPECT_EQ(v[1], double(a[2 * i + 1])) << i;
    // The adversary's observation is the environment's: env i's row of the observations the step started from.
    const auto seen = static_cast<ExternalDisturbance&>(venv.disturbance(i)).last_observation();
    EXPECT_EQ(std::vector<float>(seen.begin(), seen.end()),
              std::vector<float>(before.begin() + 4 * i, before.begin() + 4 * i + 4));
  }
}

}  // namespace
}  // namespace hjarl::sim
