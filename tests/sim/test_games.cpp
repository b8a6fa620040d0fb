// The reach-avoid games against hand-computed motion and outcomes: exact straight lines, capture and arrival
// at the step the geometry gives, arrival before capture, disk vs box actions; Dubins circles of radius v / w
// and heading wrap; the HJ attackers win from inside their value functions' winning sets.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hjarl/sim/basic_disturbances.hpp"
#include "hjarl/sim/game_attackers.hpp"
#include "hjarl/sim/reach_avoid_dubins.hpp"
#include "hjarl/sim/reach_avoid_sig.hpp"
#include "sim_test_support.hpp"

namespace hjarl::sim {
namespace {

struct Sig {
  ReachAvoidSig env;
  std::vector<float> obs = std::vector<float>(4);
  RandomStream rng{5};
  explicit Sig(const ReachAvoidSigConfig& c = {}) : env(c) {}
  void start(std::vector<double> s) {
    env.reset(rng, obs);
    env.set_state(s, obs);
  }
  StepResult step(float ax, float ay) {
    const float a[2] = {ax, ay};
    return env.step(a, obs);
  }
};

TEST(SigGame, DefenderMovesOnAnExactStraightLine) {
  Sig g;
  NoDisturbance none;
  g.env.set_disturbance(&none);
  g.start({-0.9, -0.9, -0.5, -0.5});
  // |(0.6f, -0.8f)| is 1 + 2e-8 in float: scaled onto the unit disk, velocity 1.5 a / |a|.
  const double n = std::hypot(double(0.6f), double(0.8f)), scale = n > 1 ? 1 / n : 1.0;
  for (int k = 1; k <= 60; ++k) {  // 60 steps: 0.36 south, clear of the map's edge
    g.step(0.6f, -0.8f);
    EXPECT_NEAR(g.env.state()[2], -0.5 + k * 0.005 * 1.5 * double(0.6f) * scale, 1e-12);
    EXPECT_NEAR(g.env.state()[3], -0.5 + k * 0.005 * 1.5 * double(-0.8f) * scale, 1e-12);
    EXPECT_EQ(g.env.state()[0], -0.9);  // the attacker stands still without a source
  }
}

TEST(SigGame, DiskActionsAreScaledOntoTheDiskAndBoxActionsClippedPerAxis) {
  Sig disk;
  disk.start({-0.9, -0.9, 0.0, 0.0});
  disk.step(1.0f, 1.0f);
  EXPECT_NEAR(disk.env.state()[2], 1.5 * 0.005 / std::sqrt(2.0), 1e-12);
  ReachAvoidSigConfig c;
  c.defender_box = true;
  Sig box(c);
  box.start({-0.9, -0.9, 0.0, 0.0});
  box.step(3.0f, 1.0f);
  EXPECT_NEAR(box.env.state()[2], 1.5 * 0.005, 1e-12);  // the authors' box: 1.5 sqrt(2) on a diagonal
  EXPECT_NEAR(box.env.state()[3], 1.5 * 0.005, 1e-12);
}

TEST(SigGame, CaptureHappensAtTheStepTheClosingSpeedGives) {
  Sig g;
  g.start({-0.5, 0.0, 0.503, 0.0});  // distance 1.003, closing at 1.5 x 0.005 = 0.0075 per step
  const int expected = static_cast<int>(std::ceil((1.003 - 0.1) / 0.0075));  // 121
  for (int k = 1; k < expected; ++k) {
    const auto r = g.step(-1.0f, 0.0f);
    ASSERT_FALSE(r.terminated) << "step " << k;
    EXPECT_NEAR(r.reward, -(1.003 - 0.0075 * k), 1e-9);
  }
  const auto r = g.step(-1.0f, 0.0f);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.info.outcome, Outcome::captured);
  EXPECT_NEAR(r.reward, 200.0 - (1.003 - 0.0075 * expected), 1e-9);
}

TEST(SigGame, ScriptedAttackerArrivesAtTheStepItsSpeedGives) {
  Sig g;
  ScriptedAttacker scripted;
  g.env.set_disturbance(&scripted);
  g.start({0.4985, 0.2, -0.8, -0.8});  // 0.1015 from x = 0.6 at speed 1: 20.3 steps of 0.005
  for (int k = 1; k <= 20; ++k) {
    ASSERT_FALSE(g.step(0.0f, 0.0f).terminated) << "step " << k;
    EXPECT_NEAR(g.env.last_attacker_velocity()[0], 1.0, 1e-12);
    EXPECT_NEAR(g.env.last_attacker_velocity()[1], 0.0, 1e-12);
  }
  const auto r = g.step(0.0f, 0.0f);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.info.outcome, Outcome::attacker_arrived);
  EXPECT_NEAR(r.reward, -std::hypot(0.4985 + 21 * 0.005 + 0.8, 1.0) - 200.0, 1e-9);
}

TEST(SigGame, ArrivalIsCheckedBeforeCapture) {
  Sig g;
  ScriptedAttacker scripted;
  g.env.set_disturbance(&scripted);
  // The attacker enters the destination with the defender 0.05 away: both would end the game; arrival wins.
  g.start({0.598, 0.2, 0.65, 0.2});
  const auto r = g.step(0.0f, 0.0f);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.info.outcome, Outcome::attacker_arrived);
  EXPECT_NEAR(r.reward, -0.047 - 200.0, 1e-9);
}

TEST(SigGame, TrainingStartsAreOutsideTheDestinationAndApart) {
  Sig g;
  for (int e = 0; e < 2000; ++e) {
    g.env.reset(g.rng, g.obs);
    const auto s = g.env.state();
    EXPECT_FALSE(in_destination(g.env.config().destinations, s[0], s[1]));
    EXPECT_GE(std::hypot(s[0] - s[2], s[1] - s[3]), 0.1);
    for (const double x : s) EXPECT_LE(std::fabs(x), 0.99);
  }
}

TEST(SigGame, HjAttackerBeatsAStandingDefenderFromEveryStartInsideTheReachAvoidSet) {
  hj::LocalValueFunction v1v1(test::sig_1v1()), v1v0(test::sig_1v0());
  SigHjAttacker attacker(v1v1, v1v0);
  Sig g;
  g.env.set_disturbance(&attacker);
  RandomStream starts(77);
  hj::ValueQueryResult q;
  int inside = 0;
  for (int trial = 0; trial < 400 && inside < 60; ++trial) {
    g.env.reset(starts, g.obs);
    const std::vector<double> s(g.env.state().begin(), g.env.state().end());
    v1v1.query(s, {}, q);
    if (!(q.values[0] < -0.02)) continue;  // inside the set, off its coarse-grid boundary
    ++inside;
    StepResult r;
    int steps = 0;
    do {
      r = g.step(0.0f, 0.0f);
      ++steps;
      const auto v = g.env.last_attacker_velocity();
      ASSERT_NEAR(std::hypot(v[0], v[1]), 1.0, 1e-9) << "the attacker slowed down (a silent zero)";
    } while (!r.terminated && !r.truncated);
    EXPECT_EQ(r.info.outcome, Outcome::attacker_arrived)
        << "start " << s[0] << ", " << s[1] << ", " << s[2] << ", " << s[3] << " ended " << outcome_name(r.info.outcome);
    // V is the time-to-go horizon 2.5 s: winning starts arrive well within it (2.5 s = 500 steps, plus slack).
    EXPECT_LE(steps, 600);
  }
  EXPECT_GE(inside, 30);
  EXPECT_GT(attacker.rule_counts()[SigHjAttacker::kOneVsOne], 0);
}

// Outside the set the 1v1 rule is not used; the 1v0 value of a 2 s horizon is saturated (flat) over most of the
// map, where the attacker takes the straight line, the exact 1v0 optimum: either way east at full speed here.
TEST(SigGame, HjAttackerRunsForTheDestinationOutsideTheSet) {
  hj::LocalValueFunction v1v1(test::sig_1v1()), v1v0(test::sig_1v0());
  SigHjAttacker attacker(v1v1, v1v0);
  Sig g;
  g.env.set_disturbance(&attacker);
  // The defender sits between the attacker and the destination: the attacker cannot win (V_1v1 > 0).
  g.start({-0.6, 0.2, 0.45, 0.2});
  hj::ValueQueryResult q;
  v1v1.query(std::vector<double>{-0.6, 0.2, 0.45, 0.2}, {}, q);
  ASSERT_GT(q.values[0], 0.0f);
  g.step(0.0f, 0.0f);
  const auto v = g.env.last_attacker_velocity();
  EXPECT_NEAR(std::hypot(v[0], v[1]), 1.0, 1e-9);
  EXPECT_GT(v[0], 0.99);
  EXPECT_EQ(attacker.rule_counts()[SigHjAttacker::kOneVsOne], 0);
  EXPECT_EQ(attacker.rule_counts()[SigHjAttacker::kOneVsZero] + attacker.rule_counts()[SigHjAttacker::kStraight], 1);
}

// ---------------------------------------------------------------------------------------------- Dubins

TEST(DubinsGame, ConstantTurnRatesDriveCirclesOfRadiusSpeedOverTurnRate) {
  ReachAvoidDubins env;
  ConstantDisturbance turn(std::vector<double>{1.0});
  env.set_disturbance(&turn);
  RandomStream rng(9);
  std::vector<float> obs(6);
  env.reset(rng, obs);
  const std::vector<double> s0{-0.5, -0.5, 0.3, 0.0, -0.3, -2.0};  // both circles inside the arena, 0.32 apart
  env.set_state(s0, obs);
  const double v = 0.22, wa = 1.0, wd = 0.5;
  // Centre of the turning circle: left of the heading by R = v / w.
  const double ca_x = s0[0] - v / wa * std::sin(s0[2]), ca_y = s0[1] + v / wa * std::cos(s0[2]);
  const double cd_x = s0[3] - v / wd * std::sin(s0[5]), cd_y = s0[4] + v / wd * std::cos(s0[5]);
  const float a[1] = {0.5f};
  for (int k = 1; k <= 200; ++k) {
    const auto r = env.step(a, obs);
    ASSERT_FALSE(r.terminated);
    const auto s = env.state();
    EXPECT_NEAR(std::hypot(s[0] - ca_x, s[1] - ca_y), v / wa, 1e-12);
    EXPECT_NEAR(std::hypot(s[3] - cd_x, s[4] - cd_y), v / wd, 1e-12);
    EXPECT_GE(s[2], -M_PI);
    EXPECT_LT(s[2], M_PI);
    EXPECT_GE(s[5], -M_PI);
    EXPECT_LT(s[5], M_PI);
    // Heading = start + w t, wrapped.
    EXPECT_NEAR(std::remainder(s[2] - (s0[2] + wa * 0.05 * k), 2 * M_PI), 0.0, 1e-9);
    EXPECT_NEAR(std::remainder(s[5] - (s0[5] + wd * 0.05 * k), 2 * M_PI), 0.0, 1e-9);
  }
}

TEST(DubinsGame, ArcStepMatchesAFinelyIntegratedCarAndWrapsTheHeading) {
  double x = 0.1, y = 0.2, th = 3.13;  // 3.13 + 0.8 x 0.05 = 3.17 > pi
  dubins_arc(x, y, th, 0.22, 0.8, 0.05);
  double ex = 0.1, ey = 0.2, eth = 3.13;
  constexpr int kN = 100000;
  for (int i = 0; i < kN; ++i) {  // midpoint rule on the exact heading
    const double mid = eth + 0.8 * 0.05 / kN / 2;
    ex += 0.22 * std::cos(mid) * 0.05 / kN;
    ey += 0.22 * std::sin(mid) * 0.05 / kN;
    eth += 0.8 * 0.05 / kN;
  }
  EXPECT_NEAR(x, ex, 1e-12);
  EXPECT_NEAR(y, ey, 1e-12);
  EXPECT_NEAR(th, 3.13 + 0.8 * 0.05 - 2 * M_PI, 1e-12);  // wraps to 3.17 - 2 pi
  EXPECT_LT(th, 0.0);
}

TEST(DubinsGame, HjAttackerReachesTheDestinationFromInsideItsReachSet) {
  hj::LocalValueFunction v1v0(test::dubins_1v0());
  DubinsHjAttacker attacker(v1v0);
  ReachAvoidDubins env;
  env.set_disturbance(&attacker);
  RandomStream rng(10);
  std::vector<float> obs(6);
  hj::ValueQueryResult q;
  int tried = 0;
  for (int trial = 0; trial < 200 && tried < 20; ++trial) {
    env.reset(rng, obs);
    // The defender far away in a corner, turning on the spot-ish: only the attacker's motion matters.
    std::vector<double> s(env.state().begin(), env.state().end());
    s[3] = -1.0, s[4] = 1.0;
    if (std::hypot(s[0] - s[3], s[1] - s[4]) < 0.8) continue;
    v1v0.query(std::vector<double>{s[0], s[1], s[2]}, {}, q);
    if (!(q.values[0] < -0.05)) continue;
    ++tried;
    env.set_state(s, obs);
    const float a[1] = {1.0f};  // the defender circles tightly in its corner
    StepResult r;
    do r = env.step(a, obs);
    while (!r.terminated && !r.truncated);
    EXPECT_EQ(r.info.outcome, Outcome::attacker_arrived) << s[0] << ", " << s[1] << ", " << s[2];
  }
  EXPECT_GE(tried, 10);
}

}  // namespace
}  // namespace hjarl::sim
