// The bridge's logic without DDS: game-frame mapping against hand computations, clamping and 0.01
// quantisation, the unicycle model against the analytic circle, every stop condition of the safety
// supervisor against hand-made odometry sequences, the referee and the game runner, the controllers.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "linear_policy.hpp"
#include "hjarl/bridge/cli_parsing.hpp"
#include "hjarl/bridge/commands.hpp"
#include "hjarl/bridge/controllers.hpp"
#include "hjarl/bridge/game.hpp"
#include "hjarl/bridge/geometry.hpp"
#include "hjarl/bridge/ros2_wire.hpp"
#include "hjarl/bridge/safety.hpp"
#include "hjarl/bridge/unicycle.hpp"
#include "hjarl/nn/serialisation.hpp"
#include "hjarl/rl/running_mean_std.hpp"

using namespace hjarl::bridge;
namespace fs = std::filesystem;

// ---- game frame ----

TEST(GameFrame, RotationAndOriginAgainstHandComputation) {
  // Arena centre at (1, 2) of the odometry frame, game x axis along odometry +y (rotation pi/2):
  // the odometry point (1, 3) is one metre along the game's x axis; (0, 2) one metre along its y axis.
  const ArenaFrame f{1.0, 2.0, kPi / 2};
  Pose2D g = f.to_game({1.0, 3.0, kPi / 2});
  EXPECT_NEAR(g.x, 1.0, 1e-12);
  EXPECT_NEAR(g.y, 0.0, 1e-12);
  EXPECT_NEAR(g.yaw, 0.0, 1e-12);
  g = f.to_game({0.0, 2.0, 0.0});
  EXPECT_NEAR(g.x, 0.0, 1e-12);
  EXPECT_NEAR(g.y, 1.0, 1e-12);
  EXPECT_NEAR(g.yaw, -kPi / 2, 1e-12);
  // 30 degrees, origin (0.5, -0.5): the point at distance 1 along the rotated axis is game (1, 0); a point
  // along the rotated y axis, (0.5 - sin 30, -0.5 + cos 30), is game (0, 1).
  const double a = kPi / 6;
  const ArenaFrame h{0.5, -0.5, a};
  g = h.to_game({0.5 + std::cos(a), -0.5 + std::sin(a), a + 0.25});
  EXPECT_NEAR(g.x, 1.0, 1e-12);
  EXPECT_NEAR(g.y, 0.0, 1e-12);
  EXPECT_NEAR(g.yaw, 0.25, 1e-12);
  g = h.to_game({0.5 - std::sin(a), -0.5 + std::cos(a), 0.0});
  EXPECT_NEAR(g.x, 0.0, 1e-12);
  EXPECT_NEAR(g.y, 1.0, 1e-12);
  // Headings wrap to [-pi, pi): odometry yaw 3.0 with rotation -1.0 is 4.0 - 2 pi.
  const ArenaFrame turned{0, 0, -1.0};
  EXPECT_NEAR(turned.to_game({0, 0, 3.0}).yaw, 4.0 - 2 * kPi, 1e-12);
  // Round trip.
  const Pose2D p{0.3, -0.7, 2.5};
  const Pose2D back = h.to_game(h.to_odom(p));
  EXPECT_NEAR(back.x, p.x, 1e-12);
  EXPECT_NEAR(back.y, p.y, 1e-12);
  EXPECT_NEAR(back.yaw, p.yaw, 1e-12);
}

TEST(GameFrame, FrameOfARobotZeroedAtAKnownPose) {
  // Switched on at game (0.5, -0.8) facing +y (pi/2): its odometry origin is there, its odometry x axis
  // points along game +y, so odometry (1, 0) is game (0.5, 0.2) and odometry (0, 1) is game (-0.5, -0.8).
  const ArenaFrame f = frame_from_start_pose({0.5, -0.8, kPi / 2});
  Pose2D g = f.to_game({0, 0, 0});
  EXPECT_NEAR(g.x, 0.5, 1e-12);
  EXPECT_NEAR(g.y, -0.8, 1e-12);
  EXPECT_NEAR(g.yaw, kPi / 2, 1e-12);
  g = f.to_game({1, 0, 0.3});
  EXPECT_NEAR(g.x, 0.5, 1e-12);
  EXPECT_NEAR(g.y, 0.2, 1e-12);
  EXPECT_NEAR(g.yaw, kPi / 2 + 0.3, 1e-12);
  g = f.to_game({0, 1, 0});
  EXPECT_NEAR(g.x, -0.5, 1e-12);
  EXPECT_NEAR(g.y, -0.8, 1e-12);
}

TEST(GameFrame, QuaternionYaw) {
  EXPECT_NEAR(yaw_of({0, 0, std::sin(kPi / 8), std::cos(kPi / 8)}), kPi / 4, 1e-12);
  EXPECT_NEAR(yaw_of({0, 0, 1, 0}), kPi, 1e-12);  // half a turn
  EXPECT_NEAR(yaw_of({0, 0, 0, 1}), 0.0, 1e-12);
  for (double y : {-3.0, -1.0, 0.2, 2.9}) EXPECT_NEAR(yaw_of(quaternion_of_yaw(y)), y, 1e-12);
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), -kPi);  // [-pi, pi)
}

// ---- commands ----

TEST(Commands, QuantiseToHundredthsWithinLimits) {
  EXPECT_NEAR(quantise(0.123, 1.0), 0.12, 1e-15);
  EXPECT_NEAR(quantise(0.127, 1.0), 0.13, 1e-15);
  EXPECT_NEAR(quantise(-0.456, 1.0), -0.46, 1e-15);
  EXPECT_EQ(quantise(0.004, 1.0), 0.0);
  EXPECT_EQ(quantise(-0.004, 1.0), 0.0);
  EXPECT_NEAR(quantise(1.5, 1.0), 1.0, 1e-15);
  EXPECT_NEAR(quantise(-3.0, 2.84), -2.84, 1e-15);
  // A limit that is not a multiple: the largest multiple below it, never above.
  EXPECT_NEAR(quantise(1.006, 1.005), 1.0, 1e-15);
  EXPECT_EQ(quantise(NAN, 1.0), 0.0);
  EXPECT_EQ(quantise(INFINITY, 1.0), 0.0);  // not a number the robot should act on
}

TEST(Commands, ClampToConfiguredAndHardwareLimits) {
  EXPECT_EQ(clamp_and_quantise({0.3, 2.0}, {0.22, 1.0}), (Command{0.22, 1.0}));
  EXPECT_EQ(clamp_and_quantise({0.3, -5.0}, {0.22, 2.84}), (Command{0.22, -2.84}));
  const Command c = clamp_and_quantise({0.2149, 0.333}, {0.22, 1.0});
  EXPECT_NEAR(c.linear, 0.21, 1e-15);
  EXPECT_NEAR(c.angular, 0.33, 1e-15);
  EXPECT_THROW((CommandLimits{0.22, 3.0}.validate()), std::invalid_argument);  // above the Burger's 2.84
  EXPECT_THROW((CommandLimits{0.3, 1.0}.validate()), std::invalid_argument);   // above 0.22 m/s
  EXPECT_THROW((CommandLimits{0.22, 0.0}.validate()), std::invalid_argument);
  EXPECT_NO_THROW((CommandLimits{0.22, 2.84}.validate()));
}

// ---- unicycle ----

TEST(Unicycle, FollowsTheAnalyticCircle) {
  // v = 0.2 m/s, w = 0.5 rad/s from the origin heading +x: a circle of radius 0.4 about (0, 0.4),
  // x = 0.4 sin(wt), y = 0.4 (1 - cos(wt)), yaw = wt.
  UnicycleRobot r;
  r.command({0.2, 0.5});
  const double dt = 0.01;
  for (int k = 1; k <= 1000; ++k) {
    r.step(dt);
    if (k % 100 == 0) {
      const double t = k * dt;
      EXPECT_NEAR(r.pose().x, 0.4 * std::sin(0.5 * t), 1e-9) << t;
      EXPECT_NEAR(r.pose().y, 0.4 * (1 - std::cos(0.5 * t)), 1e-9) << t;
      EXPECT_NEAR(r.pose().yaw, wrap_angle(0.5 * t), 1e-9) << t;
    }
  }
}

TEST(Unicycle, AppliesTheFirmwareLimitsAndResolutionAndKeepsDriving) {
  UnicycleRobot r({1.0, -1.0, kPi / 2});
  r.command({0.5, 5.0});
  EXPECT_EQ(r.applied(), (Command{0.22, 2.84}));
  r.command({0.123, -0.456});
  EXPECT_NEAR(r.applied().linear, 0.12, 1e-15);
  EXPECT_NEAR(r.applied().angular, -0.46, 1e-15);
  r.command({0.1, 0.0});
  // No command for 2 s: the firmware keeps the last one, so the robot drives 0.2 m along +y.
  for (int k = 0; k < 200; ++k) r.step(0.01);
  EXPECT_NEAR(r.pose().x, 1.0, 1e-12);
  EXPECT_NEAR(r.pose().y, -0.8, 1e-12);
  r.command({NAN, 1.0});
  EXPECT_EQ(r.applied(), (Command{0.0, 1.0}));
}

// ---- safety supervisor ----

namespace {
OdometryReading at(double t, double x, double y, double yaw = 0.0) { return {t, {x, y, yaw}, true}; }

// Both robots report at 20 Hz from t0 to t1, the defender moving +x at 0.22 m/s.
void feed(SafetySupervisor& s, double t0, double t1, bool attacker = true) {
  for (int k = 0; t0 + 0.05 * k <= t1 + 1e-9; ++k) {
    const double t = t0 + 0.05 * k;
    s.on_reading(kDefender, at(t, -0.5 + 0.22 * t, 0.0));
    if (attacker) s.on_reading(kAttacker, at(t, 0.5, 0.5, 1.0));
    ASSERT_FALSE(s.check(t)) << t << " " << stop_reason_name(s.reason());
  }
}
}  // namespace

TEST(Safety, StaleOdometryAfterHalfASecond) {
  SafetySupervisor s;
  s.reset(0.0);
  feed(s, 0.0, 1.0);
  feed(s, 1.05, 1.45, /*attacker=*/false);  // the attacker's last reading was at 1.0
  s.on_reading(kDefender, at(1.5, -0.17, 0.0));
  EXPECT_FALSE(s.check(1.5));                 // exactly 0.5 s: not yet
  EXPECT_TRUE(s.check(1.51));
  EXPECT_EQ(s.reason(), StopReason::stale_odometry);
  EXPECT_EQ(s.robot(), kAttacker);
  // Latched: fresh readings do not clear it.
  s.on_reading(kAttacker, at(1.52, 0.5, 0.5, 1.0));
  EXPECT_TRUE(s.check(1.52));
}

TEST(Safety, NoReadingAtAllIsStaleFromTheStart) {
  SafetySupervisor s;
  s.reset(10.0);
  s.on_reading(kDefender, at(10.2, 0, 0));
  EXPECT_FALSE(s.check(10.5));
  EXPECT_TRUE(s.check(10.51));
  EXPECT_EQ(s.robot(), kAttacker);
}

TEST(Safety, InvalidOdometry) {
  const double ok[] = {0.1, 0.2, 0.0};
  const double nan[] = {0.1, NAN, 0.0};
  const double inf[] = {INFINITY, 0.2, 0.0};
  EXPECT_TRUE(odometry_values_valid(ok, 3, {0, 0, 0, 1}));
  EXPECT_FALSE(odometry_values_valid(nan, 3, {0, 0, 0, 1}));
  EXPECT_FALSE(odometry_values_valid(inf, 3, {0, 0, 0, 1}));
  EXPECT_FALSE(odometry_values_valid(ok, 3, {0, 0, 0, 0}));    // zero quaternion: no yaw
  EXPECT_FALSE(odometry_values_valid(ok, 3, {0, 0, 0.5, 0.5}));  // |q| = 0.71
  EXPECT_FALSE(odometry_values_valid(ok, 3, {0, 0, NAN, 1}));
  SafetySupervisor s;
  s.reset(0.0);
  feed(s, 0.0, 0.5);
  s.on_reading(kDefender, {0.55, {NAN, NAN, NAN}, false});
  EXPECT_TRUE(s.stopped());
  EXPECT_EQ(s.reason(), StopReason::invalid_odometry);
  EXPECT_EQ(s.robot(), kDefender);
  // A NaN pose flagged valid (should not happen) trips too.
  SafetySupervisor t;
  t.reset(0.0);
  t.on_reading(kAttacker, at(0.0, 0.1, NAN));
  EXPECT_EQ(t.reason(), StopReason::invalid_odometry);
}

TEST(Safety, JumpsInPositionAndHeading) {
  {
    SafetySupervisor s;
    s.reset(0.0);
    feed(s, 0.0, 0.5);
    // 0.3 m in 0.05 s (6 m/s): more than 0.15 + 0.44 x 0.05.
    s.on_reading(kAttacker, at(0.55, 0.8, 0.5, 1.0));
    EXPECT_EQ(s.reason(), StopReason::odometry_jump);
    EXPECT_EQ(s.robot(), kAttacker);
  }
  {
    SafetySupervisor s;
    s.reset(0.0);
    feed(s, 0.0, 0.5);
    // 1.5 rad in 0.05 s: more than 0.8 + 5.68 x 0.05 = 1.084.
    s.on_reading(kAttacker, at(0.55, 0.5, 0.5, 2.5));
    EXPECT_EQ(s.reason(), StopReason::odometry_jump);
  }
  {
    // After a 0.4 s gap (not stale) a robot at full speed has moved 0.088 m: allowed.
    SafetySupervisor s;
    s.reset(0.0);
    s.on_reading(kDefender, at(0.0, 0.0, 0.0));
    s.on_reading(kAttacker, at(0.0, 0.5, 0.5));
    s.on_reading(kDefender, at(0.4, 0.088, 0.0, 0.4));
    s.on_reading(kAttacker, at(0.4, 0.5, 0.5, -1.1));  // 2.84 rad/s x 0.4 s
    EXPECT_FALSE(s.check(0.4)) << stop_reason_name(s.reason());
  }
}

TEST(Safety, LeavingTheArena) {
  SafetySupervisor s;
  s.reset(0.0);
  s.on_reading(kDefender, at(0.0, 1.1, -1.1));  // on the boundary: inside
  s.on_reading(kAttacker, at(0.0, 0.0, 0.0));
  EXPECT_FALSE(s.check(0.0));
  s.on_reading(kDefender, at(0.05, 1.1, -1.1001));
  EXPECT_EQ(s.reason(), StopReason::out_of_arena);
  EXPECT_EQ(s.robot(), kDefender);
  SafetyLimits wide;
  wide.arena_margin = 0.1;
  SafetySupervisor m(wide);
  m.reset(0.0);
  m.on_reading(kAttacker, at(0.0, -1.15, 0.0));
  EXPECT_FALSE(m.stopped());
  m.on_reading(kAttacker, at(0.05, -1.21, 0.0));
  EXPECT_EQ(m.reason(), StopReason::out_of_arena);
}

TEST(Safety, ExternalReasonsAndTheFirstReasonStays) {
  for (StopReason r : {StopReason::game_over, StopReason::estop, StopReason::shutdown}) {
    SafetySupervisor s;
    s.reset(0.0);
    feed(s, 0.0, 0.2);
    s.trip(r);
    EXPECT_TRUE(s.check(0.2));
    EXPECT_EQ(s.reason(), r);
    s.on_reading(kDefender, at(0.25, 5.0, 5.0));  // would be a jump and out of the arena
    s.trip(StopReason::shutdown);
    EXPECT_EQ(s.reason(), r);
    s.reset(1.0);
    EXPECT_FALSE(s.stopped());
  }
}

// ---- referee and game runner ----

namespace {
// Out of line: GCC 12 inlines the default destinations into every caller and warns falsely (-Wmaybe-uninitialized).
[[gnu::noinline]] GameConfig test_config() {
  GameConfig c;
  c.defender_limits = {0.22, 1.0};
  c.attacker_limits = {0.22, 1.0};
  return c;
}

struct ConstantTurn final : TurnController {
  explicit ConstantTurn(double rate) : w(rate) {}
  std::string name() const override { return "constant"; }
  double turn(const GameState&) override { return w; }
  double w;
};

// Feeds both robots' readings (game frame) at time t, then ticks.
TickOutput step(GameRunner& g, double t, Pose2D d, Pose2D a) {
  g.on_reading(kDefender, {t, d, true});
  g.on_reading(kAttacker, {t, a, true});
  return g.tick(t);
}
}  // namespace

TEST(Referee, ArrivalThenCaptureThenTimeLimit) {
  const hjarl::sim::ReachAvoidDubinsConfig game;
  // Attacker inside the destination [0.6, 0.8] x [0.1, 0.3] and within capture range: arrival wins (as the env).
  EXPECT_EQ(referee(game, {0.7, 0.2, 0, 0.75, 0.2, 0}, 1.0), hjarl::sim::Outcome::attacker_arrived);
  EXPECT_EQ(referee(game, {0.0, 0.0, 0, 0.18, 0.24, 0}, 1.0), hjarl::sim::Outcome::captured);  // 0.30 m
  EXPECT_EQ(referee(game, {0.0, 0.0, 0, 0.18, 0.25, 0}, 1.0), hjarl::sim::Outcome::running);
  EXPECT_EQ(referee(game, {0.0, 0.0, 0, 1.0, 0.0, 0}, 15.0), hjarl::sim::Outcome::time_limit);
  EXPECT_EQ(referee(game, {0.0, 0.0, 0, 1.0, 0.0, 0}, 14.95), hjarl::sim::Outcome::running);
}

TEST(GameRunner, WaitsForBothRobotsThenPlaysUntilCapture) {
  GameRunner g(test_config(), std::make_unique<ConstantTurn>(3.0), std::make_unique<ConstantTurn>(-0.123));
  g.on_reading(kDefender, {0.0, {0, 0, 0}, true});
  TickOutput o = g.tick(0.0);
  EXPECT_EQ(o.phase, Phase::waiting);
  EXPECT_TRUE(o.defender.is_zero());
  EXPECT_TRUE(o.attacker.is_zero());
  o = step(g, 0.05, {-0.17, 0, 0}, {0.17, 0, kPi});
  EXPECT_EQ(o.phase, Phase::playing);
  EXPECT_EQ(o.defender, (Command{0.22, 1.0}));  // 3 rad/s clamped to the turn rate
  EXPECT_NEAR(o.attacker.angular, -0.12, 1e-15);
  EXPECT_NEAR(o.attacker.linear, 0.22, 1e-15);
  o = step(g, 0.10, {-0.16, 0, 0}, {0.16, 0, kPi});  // 0.32 m apart
  EXPECT_EQ(o.phase, Phase::playing);
  o = step(g, 0.15, {-0.14, 0, 0}, {0.15, 0, kPi});  // 0.29 m apart
  EXPECT_TRUE(o.game_ended);
  EXPECT_TRUE(o.defender.is_zero());
  EXPECT_TRUE(o.attacker.is_zero());
  EXPECT_EQ(g.record().outcome, "captured");
  EXPECT_EQ(g.record().stop_reason, StopReason::game_over);
  EXPECT_EQ(g.record().steps.size(), 3u);
  EXPECT_NEAR(g.record().initial_state[3], -0.17, 1e-15);
  o = g.tick(0.2);
  EXPECT_EQ(o.phase, Phase::finished);
  EXPECT_TRUE(o.defender.is_zero());
  const auto j = g.record().to_json();
  EXPECT_EQ(j["outcome"], "captured");
  EXPECT_EQ(j["commands"][0][1], 1.0);
}

TEST(GameRunner, StartsOnlyFromAValidStartStateAndPlaysAgainAfterNextGame) {
  const hjarl::sim::ReachAvoidDubinsConfig game;
  EXPECT_EQ(start_problem(game, {-0.5, 0, 0, 0.5, 0, 0}), "");
  EXPECT_EQ(start_problem(game, {0.7, 0.2, 0, -0.5, 0, 0}), "the attacker is in the destination");
  EXPECT_EQ(start_problem(game, {0.0, 0.0, 0, 0.2, 0.2, 0}), "the robots are within capture range");
  EXPECT_EQ(start_problem(game, {0.0, 0.0, 0, 1.2, 0.0, 0}), "the defender is outside the arena");
  EXPECT_EQ(start_problem(game, {0.0, -1.2, 0, 0.5, 0.0, 0}), "the attacker is outside the arena");

  GameRunner g(test_config(), std::make_unique<ConstantTurn>(0.0), std::make_unique<ConstantTurn>(0.0));
  // Within capture range: no game starts, zero commands.
  TickOutput o = step(g, 0.0, {-0.1, 0, 0}, {0.1, 0, kPi});
  EXPECT_EQ(o.phase, Phase::waiting);
  EXPECT_EQ(g.waiting_for(), "the robots are within capture range");
  EXPECT_TRUE(o.defender.is_zero());
  // Facing each other 0.32 m apart: the game starts and ends in capture one tick later.
  o = step(g, 0.05, {-0.16, 0, 0}, {0.16, 0, kPi});
  EXPECT_EQ(o.phase, Phase::playing);
  o = step(g, 0.10, {-0.145, 0, 0}, {0.145, 0, kPi});
  EXPECT_TRUE(o.game_ended);
  EXPECT_EQ(g.record().game, 1);
  EXPECT_EQ(g.record().outcome, "captured");
  // The next game waits until the robots have been moved apart, then starts afresh.
  g.next_game();
  EXPECT_EQ(g.record().game, 2);
  EXPECT_TRUE(g.record().steps.empty());
  o = step(g, 5.0, {-0.145, 0, 0}, {0.145, 0, kPi});
  EXPECT_EQ(o.phase, Phase::waiting);
  o = step(g, 9.0, {-0.8, 0, 0}, {0.8, 0.5, kPi});
  EXPECT_EQ(o.phase, Phase::playing);
  EXPECT_NEAR(g.record().initial_state[0], 0.8, 1e-15);
  EXPECT_FALSE(g.supervisor().stopped());  // the supervisor was reset: the earlier game_over is gone
}

TEST(GameRunner, ProtocolStartWaitsForTheRobotsToStandAtTheStart) {
  GameRunner g(test_config(), std::make_unique<ConstantTurn>(0.0), std::make_unique<ConstantTurn>(0.0));
  GameRunner::RequiredStart r;
  r.state = {-0.9, 0.2, 0.0, 0.5, -0.3, 1.57};  // game 1 of configs/bridge/seven_games.csv
  g.require_start(r);
  // Far from the start: waiting; zeros for the first second only, then silence (teleop may drive).
  TickOutput o = step(g, 0.0, {0.0, 0.0, 0.0}, {-0.5, 0.5, 0.0});
  EXPECT_EQ(o.phase, Phase::waiting);
  EXPECT_TRUE(o.send);
  EXPECT_NE(g.waiting_for().find("the attacker is 0.50 m"), std::string::npos) << g.waiting_for();
  o = step(g, 1.01, {0.0, 0.0, 0.0}, {-0.5, 0.5, 0.0});
  EXPECT_FALSE(o.send);
  // The attacker arrives, the defender is 0.2 rad off its heading: still waiting.
  o = step(g, 2.0, {0.5, -0.3, 1.2}, {-0.88, 0.2, 0.05});
  EXPECT_NE(g.waiting_for().find("defender"), std::string::npos) << g.waiting_for();
  // Both within tolerance: one second of standing still (< 2 cm) before the game starts.
  o = step(g, 3.0, {0.52, -0.3, 1.5}, {-0.88, 0.2, 0.05});
  EXPECT_EQ(o.phase, Phase::waiting);
  EXPECT_EQ(g.waiting_for(), "the robots are at their starts, settling");
  o = step(g, 3.5, {0.55, -0.3, 1.5}, {-0.88, 0.2, 0.05});  // the defender moved 3 cm: the second restarts
  o = step(g, 4.4, {0.55, -0.3, 1.5}, {-0.88, 0.2, 0.05});
  EXPECT_EQ(o.phase, Phase::waiting);
  o = step(g, 4.5, {0.55, -0.3, 1.5}, {-0.88, 0.2, 0.05});
  EXPECT_EQ(o.phase, Phase::playing);
  EXPECT_TRUE(o.send);
  EXPECT_NEAR(g.record().initial_state[3], 0.55, 1e-15);
}

TEST(GameRunner, TimeLimitAfterFifteenSeconds) {
  GameRunner g(test_config(), std::make_unique<ConstantTurn>(0.0), std::make_unique<ConstantTurn>(0.0));
  TickOutput o;
  int ticks = 0;
  for (int k = 0; k <= 400 && !o.game_ended; ++k, ++ticks) o = step(g, 0.05 * k, {-1, -1, 0}, {-1, 1, 0});
  EXPECT_TRUE(o.game_ended);
  EXPECT_EQ(g.record().outcome, "time_limit");
  EXPECT_EQ(ticks, 301);  // 300 commanded steps, then the stopping one at 15 s
}

TEST(GameRunner, StaleOdometryAbortsWithZeroCommands) {
  GameRunner g(test_config(), std::make_unique<ConstantTurn>(0.5), nullptr);  // manual attacker
  TickOutput o = step(g, 0.0, {-0.5, 0, 0}, {0.5, 0.5, 0});
  EXPECT_FALSE(o.send_attacker);
  EXPECT_FALSE(o.defender.is_zero());
  g.on_reading(kAttacker, {0.05, {0.5, 0.5, 0}, true});
  for (double t = 0.05; t < 0.55; t += 0.05) {
    g.on_reading(kDefender, {t, {-0.5, 0, 0}, true});
    o = g.tick(t);
    ASSERT_EQ(o.phase, Phase::playing) << t;
  }
  g.on_reading(kDefender, {0.6, {-0.5, 0, 0}, true});
  o = g.tick(0.6);  // the attacker's last reading is 0.55 s old
  EXPECT_TRUE(o.game_ended);
  EXPECT_TRUE(o.defender.is_zero());
  EXPECT_EQ(g.record().outcome, "aborted");
  EXPECT_EQ(g.record().stop_reason, StopReason::stale_odometry);
  EXPECT_EQ(g.record().stop_robot, kAttacker);
  EXPECT_EQ(g.record().attacker, "manual");
}

TEST(GameRunner, EstopShutdownAndBadOdometryStopTheGame) {
  for (StopReason r : {StopReason::estop, StopReason::shutdown}) {
    GameRunner g(test_config(), std::make_unique<ConstantTurn>(0.5), std::make_unique<ConstantTurn>(0.5));
    step(g, 0.0, {-0.5, 0, 0}, {0.5, 0.5, 0});
    g.trip(r);
    const TickOutput o = step(g, 0.05, {-0.49, 0, 0}, {0.5, 0.49, 0});
    EXPECT_TRUE(o.game_ended);
    EXPECT_TRUE(o.defender.is_zero() && o.attacker.is_zero());
    EXPECT_EQ(g.record().stop_reason, r);
  }
  {
    GameRunner g(test_config(), std::make_unique<ConstantTurn>(0.5), std::make_unique<ConstantTurn>(0.5));
    step(g, 0.0, {-0.5, 0, 0}, {0.5, 0.5, 0});
    g.on_reading(kDefender, {0.05, {NAN, NAN, NAN}, false});
    const TickOutput o = step(g, 0.05, {-0.49, 0, 0}, {0.5, 0.49, 0});
    EXPECT_TRUE(o.game_ended);
    EXPECT_EQ(g.record().stop_reason, StopReason::invalid_odometry);
  }
  {
    GameRunner g(test_config(), std::make_unique<ConstantTurn>(0.5), std::make_unique<ConstantTurn>(0.5));
    step(g, 0.0, {-0.5, 0, 0}, {0.5, 1.09, kPi / 2});
    const TickOutput o = step(g, 0.05, {-0.49, 0, 0}, {0.5, 1.101, kPi / 2});
    EXPECT_TRUE(o.game_ended);
    EXPECT_EQ(g.record().stop_reason, StopReason::out_of_arena);
  }
  {
    // A shutdown before any game started: finished, nothing recorded, zero sent.
    GameRunner g(test_config(), std::make_unique<ConstantTurn>(0.5), std::make_unique<ConstantTurn>(0.5));
    g.trip(StopReason::shutdown);
    const TickOutput o = g.tick(0.0);
    EXPECT_EQ(o.phase, Phase::finished);
    EXPECT_FALSE(o.game_ended);
    EXPECT_TRUE(o.defender.is_zero());
  }
}

// ---- controllers ----

TEST(Controllers, PursuitTurnsTowardsTheAttacker) {
  PursuitDefender p(1.0);
  // Defender at the origin heading +x; attacker at (1, 0.1): bearing atan(0.1), turn 5 x 0.0997.
  EXPECT_NEAR(p.turn({1.0, 0.1, 0, 0, 0, 0}), 5.0 * std::atan(0.1), 1e-12);
  EXPECT_DOUBLE_EQ(p.turn({0.0, 1.0, 0, 0, 0, 0}), 1.0);    // a quarter turn left: saturated
  EXPECT_DOUBLE_EQ(p.turn({0.0, -1.0, 0, 0, 0, 0}), -1.0);
}

TEST(Controllers, ScriptedAttackerTurnsTowardsTheDestination) {
  auto a = make_scripted_attacker({});
  // Attacker at (0, 0.2) heading +x: the destination's nearest point (0.6, 0.2) is straight ahead.
  EXPECT_NEAR(a->turn({0.0, 0.2, 0.0, -1, -1, 0}), 0.0, 1e-9);
  // Heading -x: it must turn (saturated at 1 rad/s either way).
  EXPECT_NEAR(std::fabs(a->turn({0.0, 0.2, 3.0, -1, -1, 0})), 1.0, 1e-9);
}

TEST(Controllers, ExportedLinearPolicyAgainstHandComputation) {
  // A policy with no hidden layer: mu = W z + b, z the normalised observation. W reads yA - yD (weights
  // +0.5, -0.5), b = 0.1; the normaliser has mean 0.2 and variance 4 in every entry (z = (x - 0.2) / 2).
  const fs::path dir = fs::temp_directory_path() / ("hjarl_bridge_policy_" + std::to_string(getpid()));
  nlohmann::json manifest = hjarl::testing::write_linear_policy(dir, 0.1f);
  PolicyDefender p(dir, 1.0);
  EXPECT_EQ(p.name(), "policy:hjarl:v7");
  // yA = 0.9, yD = -0.3: mu = 0.5 (0.9 - 0.2)/2 - 0.5 (-0.3 - 0.2)/2 + 0.1 = 0.175 + 0.125 + 0.1 = 0.4.
  EXPECT_NEAR(p.turn({0.1, 0.9, 0.3, -0.2, -0.3, 1.0}), 0.4, 1e-5);
  // The action scales with the turn rate.
  PolicyDefender fast(dir, 2.0);
  EXPECT_NEAR(fast.turn({0.1, 0.9, 0.3, -0.2, -0.3, 1.0}), 0.8, 1e-5);
  // xy beyond the arena are clamped onto it (as the environment's observation): yA = 5 reads as 1.1.
  EXPECT_NEAR(p.turn({0.1, 5.0, 0.3, -0.2, -0.3, 1.0}), 0.5 * 0.45 + 0.125 + 0.1, 1e-5);
  // A manifest of another task is refused, naming it.
  manifest["task"] = "reach_avoid_sig";
  std::ofstream(dir / "manifest.json") << manifest.dump();
  try {
    PolicyDefender bad(dir, 1.0);
    FAIL() << "accepted a reach_avoid_sig policy";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("reach_avoid_sig"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// ---- wire conversions and flags ----

TEST(Wire, TopicNamesAndOdometryRoundTrip) {
  EXPECT_EQ(ros2_topic("tb3_0", "odom"), "rt/tb3_0/odom");
  EXPECT_EQ(ros2_topic("/tb3_1/", "cmd_vel"), "rt/tb3_1/cmd_vel");
  EXPECT_EQ(ros2_topic("", "cmd_vel"), "rt/cmd_vel");
  EXPECT_THROW(ros2_topic("tb3-0", "odom"), std::invalid_argument);
  nav_msgs::msg::Odometry m;
  fill_odometry(m, {1.0, 3.0, kPi / 2}, {0.22, -0.5}, 1700000000.25, "tb3_0/odom", "tb3_0/base_footprint");
  EXPECT_EQ(m.header().stamp().sec(), 1700000000);
  EXPECT_EQ(m.header().stamp().nanosec(), 250000000u);
  EXPECT_EQ(m.child_frame_id(), "tb3_0/base_footprint");
  EXPECT_DOUBLE_EQ(m.twist().twist().linear().x(), 0.22);
  const OdometryReading r = reading_from_odometry(m, {1.0, 2.0, kPi / 2}, 5.0);
  EXPECT_TRUE(r.valid);
  EXPECT_NEAR(r.pose.x, 1.0, 1e-12);
  EXPECT_NEAR(r.pose.y, 0.0, 1e-12);
  EXPECT_NEAR(r.pose.yaw, 0.0, 1e-12);
  m.pose().pose().position().y(NAN);
  EXPECT_FALSE(reading_from_odometry(m, {}, 5.0).valid);
}

TEST(Flags, ProtocolStartsFile) {
  const auto starts = load_start_states(std::string(HJARL_SOURCE_DIR) + "/configs/bridge/seven_games.csv");
  ASSERT_EQ(starts.size(), 7u);
  const hjarl::sim::ReachAvoidDubinsConfig game;
  for (const auto& s : starts) EXPECT_EQ(start_problem(game, s), "");  // every one a valid start
  EXPECT_DOUBLE_EQ(starts[0][0], -0.9);
  EXPECT_DOUBLE_EQ(starts[6][5], 0.0);
  const fs::path bad = fs::temp_directory_path() / ("hjarl_bridge_starts_" + std::to_string(getpid()) + ".csv");
  std::ofstream(bad) << "# comment\n1,0,0,0,0.5,0.5,0\n3,0,0,0,0.5,0.5,0\n";
  try {
    load_start_states(bad.string());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":3: game 3, expected 2"), std::string::npos) << e.what();
  }
  std::ofstream(bad) << "1,0,0,0,0.5\n";
  EXPECT_THROW(load_start_states(bad.string()), std::runtime_error);
  fs::remove(bad);
}

TEST(Flags, NumbersAndDomain) {
  EXPECT_EQ(parse_numbers("--pose", "0.5,-1,2", 3), (std::vector<double>{0.5, -1, 2}));
  try {
    parse_numbers("--pose", "0.5,x,2", 3);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--pose 0.5,x,2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_numbers("--arena", "1,2", 3), std::invalid_argument);
  EXPECT_THROW(parse_numbers("--arena", "1,2,nan", 3), std::invalid_argument);
  EXPECT_EQ(resolve_domain_id(7), 7);
  EXPECT_THROW(resolve_domain_id(300), std::invalid_argument);
  setenv("ROS_DOMAIN_ID", "42", 1);
  EXPECT_EQ(resolve_domain_id(-1), 42);
  setenv("ROS_DOMAIN_ID", "4x", 1);
  EXPECT_THROW(resolve_domain_id(-1), std::invalid_argument);
  unsetenv("ROS_DOMAIN_ID");
  EXPECT_EQ(resolve_domain_id(-1), 0);
}
