// The quadrotor against physics: hover balances gravity, free fall is z0 - g t^2 / 2, a pure roll torque gives
// phi'' = tau / Ixx, torque-free tumbling conserves world-frame angular momentum and energy, SUNDIALS and RK4
// agree; crash rules; and the HJ worst case beats a fixed PD attitude controller sooner than random and
// constant disturbances of the same bound.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "hjarl/sim/basic_disturbances.hpp"
#include "hjarl/sim/hj_disturbance.hpp"
#include "hjarl/sim/quadrotor.hpp"
#include "sim_test_support.hpp"

namespace hjarl::sim {
namespace {

constexpr double kM = 0.027, kG = 9.8, kFmax = kM * kG * 2.25 / 4, kC = 0.0397 / 1.4142135623730951;

struct Quad {
  Quadrotor env;
  std::vector<float> obs = std::vector<float>(17);
  RandomStream rng{1};
  explicit Quad(const QuadrotorConfig& c = {}) : env(c) {}
  void start(const std::vector<double>& s) {
    env.reset(rng, obs);
    env.set_state(s, obs);
  }
  StepResult step(std::array<float, 4> a) { return env.step(a, obs); }
};

std::vector<double> at_rest(double z, std::array<double, 3> rates = {0, 0, 0}) {
  return {0, 0, z, 0, 0, 0, 1, 0, 0, 0, rates[0], rates[1], rates[2]};
}
// Motor force of a float command, by the reference's formula: F_max clip((30000 + 30000 a) / 60000, 0, 1).
double force_of(float a) { return kFmax * std::clamp((30000.0 + 30000.0 * a) / 60000.0, 0.0, 1.0); }

TEST(Quadrotor, HoverThrustBalancesGravityWithinAMillimetreOverOneSecond) {
  Quad q;
  q.start(at_rest(1.0));
  const float hover = static_cast<float>(2.0 * (kM * kG / 4) / kFmax - 1.0);  // 2/2.25 - 1
  for (int k = 0; k < 100; ++k) ASSERT_FALSE(q.step({hover, hover, hover, hover}).terminated);
  const auto s = q.env.state();
  EXPECT_LT(std::hypot(s[0], s[1], s[2] - 1.0), 1e-3);
  for (int i = 10; i < 13; ++i) EXPECT_EQ(s[i], 0.0);  // equal forces: exactly no torque
}

TEST(Quadrotor, MotorsOffFallFreelyWithG) {
  Quad q;
  q.start(at_rest(100.0));
  for (int k = 0; k < 100; ++k) q.step({-1, -1, -1, -1});
  const double t = 1.0;
  EXPECT_NEAR(q.env.state()[2], 100.0 - 0.5 * kG * t * t, 1e-9);  // RK4 is exact on a quadratic
  EXPECT_NEAR(q.env.state()[5], -kG * t, 1e-9);
}

TEST(Quadrotor, PureRollTorqueGivesTheAnalyticAngularAcceleration) {
  Quad q;
  q.start(at_rest(100.0));
  const float hi = 0.1f, lo = -0.3f;  // motors 0, 1 (left, +y) stronger than 2, 3
  const double tau = kC * (2 * force_of(hi) - 2 * force_of(lo));
  const double alpha = tau / 1.4e-5;
  q.step({hi, hi, lo, lo});
  const double t = 0.01;
  const auto s = q.env.state();
  EXPECT_NEAR(s[10], alpha * t, 1e-9 * alpha);
  EXPECT_NEAR(s[11], 0.0, 1e-12);
  EXPECT_NEAR(s[12], 0.0, 1e-12);
  const auto e = euler_from_quaternion(s.data() + kQuat);
  EXPECT_NEAR(e[0], 0.5 * alpha * t * t, 1e-6 * alpha * t * t);  // phi = alpha t^2 / 2
  EXPECT_NEAR(e[1], 0.0, 1e-12);
}

TEST(Quadrotor, TorqueFreeTumblingConservesAngularMomentumAndEnergy) {
  for (const auto kind : {IntegratorKind::rk4, IntegratorKind::arkode_rk4, IntegratorKind::arkode_erk}) {
    SCOPED_TRACE(integrator_name(kind));
    QuadrotorConfig c;
    c.integrator.kind = kind;
    c.integrator.relative_tolerance = 1e-10;
    c.integrator.absolute_tolerance = 1e-12;
    c.max_tilt = 3.2;  // tumbling is the point here: no attitude crash
    c.max_steps = 100000;
    Quad q(c);
    q.start(at_rest(1000.0, {3.0, -2.0, 5.0}));
    const double I[3] = {1.4e-5, 1.4e-5, 2.17e-5};
    auto world_momentum = [&] {
      const auto s = q.env.state();
      const double w = s[6], x = s[7], y = s[8], z = s[9];
      const double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                              {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                              {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
      std::array<double, 4> L{};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) L[i] += R[i][j] * I[j] * s[10 + j];
      for (int j = 0; j < 3; ++j) L[3] += 0.5 * I[j] * s[10 + j] * s[10 + j];  // kinetic energy
      return L;
    };
    const auto L0 = world_momentum();
    for (int k = 0; k < 100; ++k) ASSERT_FALSE(q.step({-1, -1, -1, -1}).terminated);  // no thrust, no torque
    const auto L1 = world_momentum();
    const double scale = std::hypot(L0[0], L0[1], L0[2]);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(L1[i], L0[i], 1e-8 * scale) << "L_" << i;
    EXPECT_NEAR(L1[3], L0[3], 1e-8 * L0[3]);
    // The body rates did change (the body is asymmetric): the check is not trivially passed.
    EXPECT_GT(std::fabs(q.env.state()[12] - 5.0) + std::fabs(q.env.state()[10] - 3.0), 1e-3);
  }
}

TEST(Quadrotor, SundialsAndRk4AgreeOnADisturbedEpisode) {
  auto run = [](IntegratorKind kind) {
    QuadrotorConfig c;
    c.integrator.kind = kind;
    c.integrator.relative_tolerance = 1e-10;
    c.integrator.absolute_tolerance = 1e-12;
    Quad q(c);
    RandomDisturbance random(std::vector<double>{5e-3, 5e-3, 0.0});
    q.env.set_disturbance(&random);
    RandomStream rng(99);
    q.env.reset(rng, q.obs);
    RandomStream actions(5);
    for (int k = 0; k < 50; ++k) {
      const float a = static_cast<float>(-0.11 + 0.05 * actions.uniform(-1, 1));
      if (q.step({a, a, a, static_cast<float>(a + 0.01)}).terminated) break;
    }
    return std::vector<double>(q.env.state().begin(), q.env.state().end());
  };
  const auto rk4 = run(IntegratorKind::rk4), ark_rk4 = run(IntegratorKind::arkode_rk4),
             ark_erk = run(IntegratorKind::arkode_erk);
  for (int i = 0; i < kQuadrotorStateDim; ++i) {
    EXPECT_NEAR(ark_rk4[i], rk4[i], 1e-10 * (1 + std::fabs(rk4[i]))) << i;  // same table, same arithmetic
    EXPECT_NEAR(ark_erk[i], rk4[i], 1e-6 * (1 + std::fabs(rk4[i]))) << i;   // both converged to the same ODE
  }
}

TEST(Quadrotor, CrashRulesAreTheReferenceOnes) {
  Quadrotor env;
  auto tilted = [&](double phi, double theta) {
    auto s = at_rest(1.0);
    const auto q = quaternion_from_euler(phi, theta, 0.3);
    for (int i = 0; i < 4; ++i) s[6 + i] = q[i];
    return env.crashed(s);
  };
  const double deg = M_PI / 180;
  EXPECT_FALSE(tilted(74 * deg, 0));
  EXPECT_TRUE(tilted(76 * deg, 0));
  EXPECT_TRUE(tilted(0, -76 * deg));
  EXPECT_FALSE(env.crashed(at_rest(1.0, {999 * deg, 0, 0})));
  EXPECT_TRUE(env.crashed(at_rest(1.0, {0, 0, -1001 * deg})));
  EXPECT_FALSE(env.crashed(at_rest(0.11)));
  EXPECT_TRUE(env.crashed(at_rest(0.09)));
  Quad q;
  q.start(at_rest(0.12));
  const auto r = q.step({-1, -1, -1, -1});  // falls 0.5 g (0.01)^2 ... no: reaches z < 0.1 within a few steps
  int steps = 1;
  StepResult last = r;
  while (!last.terminated && steps < 50) last = q.step({-1, -1, -1, -1}), ++steps;
  EXPECT_EQ(last.info.outcome, Outcome::crashed);
  EXPECT_NEAR(last.reward, -100.0 - std::hypot(0.0, q.env.state()[2] - 1.0) - 1e-4 * 2.0, 1e-6);
  // z = 0.12 - g t^2 / 2 < 0.1 first after t = sqrt(0.04 / 9.8) = 0.0639 s: the 13th physics step, control step 7.
  EXPECT_EQ(steps, 7);
}

TEST(Quadrotor, InitialStatesFollowTheReferenceDistribution) {
  Quad q;
  const double deg = M_PI / 180;
  for (int e = 0; e < 500; ++e) {
    q.env.reset(q.rng, q.obs);
    const auto s = q.env.state();
    const auto eul = euler_from_quaternion(s.data() + kQuat);
    for (int i = 0; i < 3; ++i) EXPECT_LE(std::fabs(s[i] - (i == 2 ? 1.0 : 0.0)), 0.25);
    EXPECT_LE(std::fabs(eul[0]), M_PI / 6 + 1e-12);
    EXPECT_LE(std::fabs(eul[1]), M_PI / 6 + 1e-12);
    for (int i = 3; i < 6; ++i) EXPECT_LE(std::fabs(s[i]), 0.1);
    EXPECT_LE(std::fabs(s[10]), 200 * deg);
    EXPECT_LE(std::fabs(s[11]), 200 * deg);
    EXPECT_LE(std::fabs(s[12]), 20 * deg);
    EXPECT_NEAR(std::hypot(std::hypot(s[6], s[7]), std::hypot(s[8], s[9])), 1.0, 1e-12);
  }
}

constexpr double kKp = 1e-2, kKd = 1e-3;  // N m / rad, N m s / rad: omega_n 27 rad/s, damping ratio 1.3
// A fixed PD attitude controller: roll/pitch torques -kp angle - kd rate, thrust that holds altitude when tilted,
// mixed onto the four motors by inverting the X layout.
std::array<float, 4> pd_controller(std::span<const double> s, double kp, double kd) {
  const auto e = euler_from_quaternion(s.data() + kQuat);
  const double tx = -kp * e[0] - kd * s[10], ty = -kp * e[1] - kd * s[11];
  const double thrust = kM * kG / std::max(0.3, std::cos(e[0]) * std::cos(e[1])) - 0.05 * s[5];
  // F0 + F1 - F2 - F3 = tx / c, -F0 + F1 + F2 - F3 = ty / c, sum = thrust, yaw balance F0 + F2 = F1 + F3.
  const double f = thrust / 4, dx = tx / (4 * kC), dy = ty / (4 * kC);
  const double F[4] = {f + dx - dy, f + dx + dy, f - dx + dy, f - dx - dy};
  std::array<float, 4> a{};
  for (int i = 0; i < 4; ++i) a[i] = static_cast<float>(std::clamp(2 * F[i] / kFmax - 1, -1.0, 1.0));
  return a;
}

TEST(Quadrotor, HjWorstCaseBeatsAPdControllerSoonerThanRandomAndConstantOfTheSameBound) {
  // Level 0.75 and its own value function: a box of +-4.0e-3 N m on roll and pitch. Measured with this controller
  // (mean length of 10 episodes, HJ / random / constant): level 0.65 1000 / 1000 / 1000 (nothing crashes it),
  // 0.73 451 / 1000 / 1000, 0.75 59 / 1000 / 903, 0.77 35 / 1000 / 613, 0.8 26 / 1000 / 26 (constant wind at the
  // box corner saturates the motors as fast as the HJ case).
  hj::LocalValueFunction vf(test::quadrotor_at_level(0.75));
  const double level = 0.75, bound = level * 5.3e-3;
  HjDisturbance hj_source = HjDisturbance::fixed({level, &vf});
  RandomDisturbance random(std::vector<double>{bound, bound, 0.0});
  ConstantDisturbance constant(std::vector<double>{bound, bound, 0.0});
  auto mean_length = [&](DisturbanceSource& src) {
    Quad q;
    q.env.set_disturbance(&src);
    RandomStream rng(2025);  // the same starts for every source
    double total = 0;
    constexpr int kEpisodes = 10;
    for (int e = 0; e < kEpisodes; ++e) {
      q.env.reset(rng, q.obs);
      StepResult r;
      do r = q.step(pd_controller(q.env.state(), kKp, kKd));
      while (!r.terminated && !r.truncated);
      total += q.env.steps();
    }
    return total / kEpisodes;
  };
  const double l_hj = mean_length(hj_source), l_random = mean_length(random), l_constant = mean_length(constant);
  RecordProperty("mean_length_hj", std::to_string(l_hj));
  RecordProperty("mean_length_random", std::to_string(l_random));
  RecordProperty("mean_length_constant", std::to_string(l_constant));
  std::printf("PD controller mean episode length: hj %.1f, random %.1f, constant %.1f\n", l_hj, l_random, l_constant);
  EXPECT_LT(l_hj, 0.5 * l_random);
  EXPECT_LT(l_hj, 0.5 * l_constant);
  // The HJ source did push: the roll and pitch torques it chose sit on the box's corners.
  const auto d = [&] {
    Quad q;
    q.env.set_disturbance(&hj_source);
    RandomStream rng(1);
    q.env.reset(rng, q.obs);
    q.step(pd_controller(q.env.state(), kKp, kKd));
    return q.env.last_disturbance();
  }();
  EXPECT_NEAR(std::fabs(d[0]), bound, 1e-9);
  EXPECT_NEAR(std::fabs(d[1]), bound, 1e-9);
}

}  // namespace
}  // namespace hjarl::sim
