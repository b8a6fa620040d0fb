// hjarl-tb3-sim and hjarl-bridge as separate processes on an isolated DDS domain, the way they run against
// real robots: a rehearsal game (pursuit defender, scripted attacker) played to capture with the robots left
// at zero velocity; zero commands when the simulated robots' odometry dies (SIGKILL), when the bridge gets
// SIGTERM, and on the e-stop topic. What the robots saw is read from the simulator's own report and from
// the topics themselves (this test is a third DDS participant).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "linear_policy.hpp"
#include "hjarl/bridge/commands.hpp"
#include "hjarl/bridge/geometry.hpp"
#include "hjarl/common/config.hpp"
#include "hjarl/hj/solve_config.hpp"
#include "hjarl/hj/value_function_file.hpp"
#include "hjarl/hj/value_function_source.hpp"
#include "hjarl/dds/endpoint.hpp"
#include "hjarl/dds/message_types.hpp"
#include "../support/test_domain.hpp"

using namespace std::chrono_literals;
using hjarl::testing::ChildProcess;
using Twist = geometry_msgs::msg::Twist;
using Odometry = nav_msgs::msg::Odometry;

namespace {

std::string tmp(const std::string& leaf) {
  return (std::filesystem::temp_directory_path() / ("hjarl_bridge_" + std::to_string(getpid()) + "_" + leaf)).string();
}

// The last command seen on a cmd_vel topic, with its arrival time.
struct CommandWatch {
  std::mutex m;
  Twist last;
  int count = 0;
  std::chrono::steady_clock::time_point at;
  bool nonzero_seen = false;
  void on(const Twist& t) {
    std::lock_guard l(m);
    last = t;
    ++count;
    at = std::chrono::steady_clock::now();
    if (t.linear().x() != 0 || t.angular().z() != 0) nonzero_seen = true;
  }
  bool last_is_zero() {
    std::lock_guard l(m);
    return count > 0 && last.linear().x() == 0 && last.angular().z() == 0 && last.linear().y() == 0;
  }
};

class BridgeProcesses : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_ = std::to_string(hjarl::testing::exclusive_test_domain());
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    for (char& ch : name)
      if (ch == '/') ch = '_';  // parameterised names hold slashes
    log_ = tmp(name + ".jsonl");
    std::filesystem::remove(log_);
  }
  void TearDown() override {
    odom_readers_.clear();
    if (HasFailure()) {
      if (sim_) std::cerr << "---- tb3-sim stderr\n" << sim_->stderr_text();
      if (bridge_) std::cerr << "---- bridge stderr\n" << bridge_->stderr_text();
    }
    std::filesystem::remove(log_);
  }
  void start_sim(const std::string& defender_pose, const std::string& attacker_pose) {
    sim_ = std::make_unique<ChildProcess>(
        "hjarl-tb3-sim",
        std::vector<std::string>{"--domain", domain_, "--ns", "def", "--pose", defender_pose, "--ns", "att", "--pose", attacker_pose},
        tmp("sim.err"));
    const std::string ready = sim_->read_line(10s);
    ASSERT_NE(ready.find("\"ready\":true"), std::string::npos) << ready << sim_->stderr_text();
  }
  void start_bridge(std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"--domain", domain_, "--defender-ns", "def", "--attacker-ns", "att", "--log", log_,
                                  "--start-timeout", "10"};
    // Rehearsal controllers unless the test names others.
    if (std::find(extra.begin(), extra.end(), "--defender") == extra.end()) args.insert(args.end(), {"--defender", "pursuit"});
    if (std::find(extra.begin(), extra.end(), "--attacker") == extra.end()) args.insert(args.end(), {"--attacker", "scripted"});
    args.insert(args.end(), extra.begin(), extra.end());
    bridge_ = std::make_unique<ChildProcess>("hjarl-bridge", args, tmp("bridge.err"));
  }
  // The simulator's exit report: one JSON line per robot, by namespace.
  std::map<std::string, nlohmann::json> stop_sim() {
    EXPECT_EQ(sim_->signal_and_wait(SIGTERM), 0);
    std::map<std::string, nlohmann::json> out;
    for (std::string line; !(line = sim_->read_line(2s)).empty();) {
      const auto j = nlohmann::json::parse(line);
      if (j.contains("ns")) out[j["ns"]] = j;
    }
    return out;
  }
  std::vector<nlohmann::json> games() {
    std::vector<nlohmann::json> out;
    std::ifstream in(log_);
    for (std::string line; std::getline(in, line);) out.push_back(nlohmann::json::parse(line));
    return out;
  }
  hjarl::dds::Participant& participant() {
    if (!participant_) {
      hjarl::dds::ParticipantOptions po;
      po.domain_id = std::stoi(domain_);
      po.name = "test_bridge";
      participant_ = std::make_unique<hjarl::dds::Participant>(po);
    }
    return *participant_;
  }
  // Odometry twist of a robot (what the robot itself says it is doing), from a fresh sample.
  // The newest sample is used: older ones may predate the last command.
  std::pair<double, double> reported_velocity(const std::string& ns) {
    auto& r = odom_readers_[ns];
    if (!r) r = std::make_unique<hjarl::dds::Reader<Odometry>>(participant(), "rt/" + ns + "/odom",
                                                                hjarl::dds::TopicKind::ros2_default);
    Odometry m;
    EXPECT_TRUE(r->take(m, 5s)) << "no odometry from " << ns;
    while (r->take(m, 0s)) {
    }
    return {m.twist().twist().linear().x(), m.twist().twist().angular().z()};
  }

  std::string domain_, log_;
  std::unique_ptr<ChildProcess> sim_, bridge_;
  std::unique_ptr<hjarl::dds::Participant> participant_;
  std::map<std::string, std::unique_ptr<hjarl::dds::Reader<Odometry>>> odom_readers_;
};

}  // namespace

TEST_F(BridgeProcesses, RehearsalGameEndsInCaptureWithTheRobotsStopped) {
  // Attacker at (-0.6, 0) heading for the destination (east), defender at (0.1, 0.1) facing it: closing at
  // 0.44 m/s from 0.71 m, capture (0.30 m) after about a second.
  start_sim("0.1,0.1,3.14159", "-0.6,0.0,0.0");
  start_bridge();
  const int code = bridge_->wait_exit(20s);
  ASSERT_EQ(code, 0) << bridge_->stderr_text();
  const auto summary = nlohmann::json::parse(bridge_->read_line(1s));
  EXPECT_EQ(summary["outcome"], "captured");
  EXPECT_LT(summary["odometry_age_mean"].get<double>(), 0.06);  // 20 Hz odometry read at 20 Hz

  // The robots themselves report zero velocity after the bridge is gone.
  for (const char* ns : {"def", "att"}) {
    const auto [v, w] = reported_velocity(ns);
    EXPECT_EQ(v, 0.0) << ns;
    EXPECT_EQ(w, 0.0) << ns;
  }
  const auto report = stop_sim();
  ASSERT_EQ(report.size(), 2u);
  for (const auto& [ns, j] : report) {
    EXPECT_EQ(j["last_command"], nlohmann::json({0.0, 0.0})) << ns;
    EXPECT_GT(j["commands_received"].get<int>(), 10) << ns;
  }
  // Independently of the bridge's referee: where the simulator left the robots, they are within capture
  // range (plus at most one 50 ms tick of both robots closing at 0.44 m/s before the zero arrived).
  const auto& d = report.at("def")["pose"];
  const auto& a = report.at("att")["pose"];
  const double distance = std::hypot(d[0].get<double>() - a[0].get<double>(), d[1].get<double>() - a[1].get<double>());
  EXPECT_LE(distance, 0.30) << distance;
  EXPECT_GT(distance, 0.30 - 0.05) << distance;

  const auto g = games();
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0]["outcome"], "captured");
  EXPECT_EQ(g[0]["stop_reason"], "game_over");
  EXPECT_EQ(g[0]["defender"], "pursuit");
  EXPECT_EQ(g[0]["attacker"], "scripted");
  const auto& states = g[0]["states"];
  ASSERT_GT(states.size(), 5u);
  const auto& last = states.back();
  EXPECT_LE(std::hypot(last[0].get<double>() - last[3].get<double>(), last[1].get<double>() - last[4].get<double>()), 0.30);
  EXPECT_NEAR(g[0]["initial_state"][3].get<double>(), 0.1, 0.03);
  // Every command but the final zero drives at the game's speed within the turn-rate limit.
  const auto& commands = g[0]["commands"];
  for (std::size_t k = 0; k + 1 < commands.size(); ++k) {
    EXPECT_DOUBLE_EQ(commands[k][0].get<double>(), 0.22);
    EXPECT_LE(std::fabs(commands[k][1].get<double>()), 1.0);
  }
  EXPECT_EQ(commands.back(), nlohmann::json({0.0, 0.0, 0.0, 0.0}));
}

TEST_F(BridgeProcesses, KilledRobotsGetZeroWithinTheStaleLimit) {
  // Far apart: the game runs for several seconds.
  start_sim("-0.9,-0.9,0.0", "-0.9,0.9,0.0");
  CommandWatch def, att;
  hjarl::dds::Reader<Twist> rd(participant(), "rt/def/cmd_vel", hjarl::dds::TopicKind::ros2_default,
                               [&](Twist& t, const hjarl::dds::SampleInfo&) { def.on(t); });
  hjarl::dds::Reader<Twist> ra(participant(), "rt/att/cmd_vel", hjarl::dds::TopicKind::ros2_default,
                               [&](Twist& t, const hjarl::dds::SampleInfo&) { att.on(t); });
  start_bridge();
  ASSERT_TRUE(hjarl::dds::wait_until([&] { return def.nonzero_seen && att.nonzero_seen; }, 10s)) << bridge_->stderr_text();
  std::this_thread::sleep_for(300ms);
  ASSERT_FALSE(def.last_is_zero());
  const auto killed = std::chrono::steady_clock::now();
  sim_->signal_and_wait(SIGKILL);
  // Stale after 0.5 s, noticed at the next tick (without odometry ticks come every 1.5 periods, 75 ms): by
  // design within 0.575 s of the last reading; the bound leaves room for a loaded machine.
  ASSERT_TRUE(hjarl::dds::wait_until([&] { return def.last_is_zero() && att.last_is_zero(); }, 2s));
  const double to_zero = std::chrono::duration<double>(def.at - killed).count();
  EXPECT_GT(to_zero, 0.45);
  EXPECT_LT(to_zero, 0.85);
  std::cerr << "zero command " << to_zero << " s after the simulator was killed\n";
  EXPECT_EQ(bridge_->wait_exit(5s), 3);
  EXPECT_TRUE(def.last_is_zero());
  EXPECT_TRUE(att.last_is_zero());
  const auto g = games();
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0]["outcome"], "aborted");
  EXPECT_EQ(g[0]["stop_reason"], "stale_odometry");
}

TEST_F(BridgeProcesses, SigtermOfTheBridgeStopsTheRobots) {
  start_sim("-0.9,-0.9,0.0", "-0.9,0.9,0.0");
  start_bridge();
  ASSERT_TRUE(hjarl::dds::wait_until([&] { return reported_velocity("def").first > 0.0; }, 10s));
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(bridge_->signal_and_wait(SIGTERM), 3);  // a game was cut short
  const auto report = stop_sim();
  ASSERT_EQ(report.size(), 2u);
  for (const auto& [ns, j] : report) {
    EXPECT_EQ(j["last_command"], nlohmann::json({0.0, 0.0})) << ns;
    EXPECT_EQ(j["applied"], nlohmann::json({0.0, 0.0})) << ns;
  }
  const auto g = games();
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0]["stop_reason"], "shutdown");
}

// The e-stop is std_msgs/Bool on rt/hjarl/estop: false changes nothing (the robots keep driving), true stops both.
TEST_F(BridgeProcesses, EstopStopsBothRobots) {
  start_sim("-0.9,-0.9,0.0", "-0.9,0.9,0.0");
  hjarl::dds::Writer<std_msgs::msg::Bool> estop(participant(), "rt/hjarl/estop", hjarl::dds::TopicKind::ros2_default);
  start_bridge();
  ASSERT_TRUE(hjarl::dds::wait_until([&] { return reported_velocity("att").first > 0.0; }, 10s));
  ASSERT_TRUE(estop.wait_for_readers(1, 5s));
  std_msgs::msg::Bool b;
  b.data(false);
  estop.write(b);
  estop.get().wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  std::this_thread::sleep_for(300ms);  // six ticks with the false sample delivered
  ASSERT_EQ(bridge_->wait_exit(20ms), -1) << "the bridge exited on e-stop false";
  EXPECT_GT(reported_velocity("def").first, 0.0);
  EXPECT_GT(reported_velocity("att").first, 0.0);
  b.data(true);
  estop.write(b);
  EXPECT_EQ(bridge_->wait_exit(5s), 3);
  const auto report = stop_sim();
  ASSERT_EQ(report.size(), 2u);
  for (const auto& [ns, j] : report) EXPECT_EQ(j["last_command"], nlohmann::json({0.0, 0.0})) << ns;
  const auto g = games();
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0]["stop_reason"], "estop");
  EXPECT_GT(g[0]["length"].get<int>(), 6);  // the false sample did not end the game
}

// Protocol mode (--starts): the game begins once both robots have stood at the listed start for a second.
TEST_F(BridgeProcesses, ProtocolModeStartsAtTheListedStart) {
  const std::string starts = tmp("starts.csv");
  std::ofstream(starts) << "# game,xA,yA,thA,xD,yD,thD\n1,-0.6,0.0,0.0,0.15,0.05,3.14\n";
  start_sim("0.1,0.1,3.14159", "-0.6,0.0,0.0");  // the defender 7 cm from its listed start: within 0.10 m
  const auto t0 = std::chrono::steady_clock::now();
  start_bridge({"--starts", starts});
  ASSERT_EQ(bridge_->wait_exit(15s), 0) << bridge_->stderr_text();
  EXPECT_GT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);  // settled first
  const auto g = games();
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0]["outcome"], "captured");
  std::filesystem::remove(starts);
}

// Manual attacker: the bridge only observes it and never publishes on its cmd_vel (here nobody drives it, so
// it stands still and the defender captures it).
TEST_F(BridgeProcesses, ManualAttackerIsObservedOnly) {
  start_sim("0.2,0.0,3.14159", "-0.4,0.0,0.0");
  start_bridge({"--attacker", "manual"});
  ASSERT_EQ(bridge_->wait_exit(15s), 0) << bridge_->stderr_text();
  const auto g = games();
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0]["attacker"], "manual");
  EXPECT_EQ(g[0]["outcome"], "captured");
  const auto report = stop_sim();
  EXPECT_EQ(report.at("att")["commands_received"], 0);
  EXPECT_EQ(report.at("def")["last_command"], nlohmann::json({0.0, 0.0}));
  EXPECT_GT(report.at("def")["commands_received"].get<int>(), 5);
}

// The simulator's odometry noise and latency, measured from outside: a robot standing still publishes
// positions scattered with the configured standard deviation, and stamps (measurement time, system clock)
// that arrive `latency` late.
TEST_F(BridgeProcesses, SimulatorNoiseAndLatency) {
  sim_ = std::make_unique<ChildProcess>("hjarl-tb3-sim",
                                        std::vector<std::string>{"--domain", domain_, "--ns", "", "--pose", "0.5,-0.5,1.0",
                                                                 "--noise-xy", "0.01", "--latency", "0.2", "--seed", "3"},
                                        tmp("sim.err"));
  ASSERT_NE(sim_->read_line(10s).find("\"ready\":true"), std::string::npos) << sim_->stderr_text();
  hjarl::dds::Reader<Odometry> r(participant(), "rt/odom", hjarl::dds::TopicKind::ros2_default);  // empty namespace
  std::vector<double> xs, delays;
  Odometry m;
  while (xs.size() < 40 && r.take(m, 3s)) {
    const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    xs.push_back(m.pose().pose().position().x());
    delays.push_back(now - (m.header().stamp().sec() + 1e-9 * m.header().stamp().nanosec()));
    EXPECT_EQ(m.header().frame_id(), "odom");
    EXPECT_EQ(m.child_frame_id(), "base_footprint");
  }
  ASSERT_EQ(xs.size(), 40u);
  double mean = 0, var = 0;
  for (double x : xs) mean += x / 40.0;
  for (double x : xs) var += (x - mean) * (x - mean) / 39.0;
  EXPECT_NEAR(mean, 0.5, 0.006);            // 4 standard errors of 0.01 / sqrt(40)
  EXPECT_NEAR(std::sqrt(var), 0.01, 0.004);  // the sample std of 40 normals is within ~25% of sigma
  std::sort(delays.begin(), delays.end());
  EXPECT_NEAR(delays[20], 0.2, 0.03) << "median delay";
}

// Faults of the simulated robots (hjarl-tb3-sim --fault) and a robot driving out of the arena: each ends the
// game with the named stop reason and both robots' last received command zero.
struct FaultCase {
  const char* name;
  std::vector<std::string> sim_args;  // after the poses
  const char* defender_pose;
  const char* attacker_pose;
  const char* reason;
  const char* robot;
};

class BridgeFaults : public BridgeProcesses, public ::testing::WithParamInterface<FaultCase> {};

TEST_P(BridgeFaults, StopBothRobots) {
  const FaultCase& c = GetParam();
  sim_ = std::make_unique<ChildProcess>(
      "hjarl-tb3-sim", [&] {
        std::vector<std::string> a{"--domain", domain_, "--ns", "def", "--pose", c.defender_pose, "--ns", "att", "--pose",
                                   c.attacker_pose};
        a.insert(a.end(), c.sim_args.begin(), c.sim_args.end());
        return a;
      }(),
      tmp("sim.err"));
  ASSERT_NE(sim_->read_line(10s).find("\"ready\":true"), std::string::npos) << sim_->stderr_text();
  start_bridge();
  EXPECT_EQ(bridge_->wait_exit(10s), 3) << bridge_->stderr_text();
  const auto g = games();
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0]["stop_reason"], c.reason);
  EXPECT_EQ(g[0]["stop_robot"], c.robot);
  EXPECT_GT(g[0]["length"].get<int>(), 5);  // the game was under way
  const auto report = stop_sim();
  ASSERT_EQ(report.size(), 2u);
  for (const auto& [ns, j] : report) EXPECT_EQ(j["last_command"], nlohmann::json({0.0, 0.0})) << ns;
}

INSTANTIATE_TEST_SUITE_P(
    Sim, BridgeFaults,
    ::testing::Values(
        FaultCase{"nan", {"--fault", "att:nan@1.5"}, "-0.9,-0.9,0", "-0.9,0.9,0", "invalid_odometry", "attacker"},
        FaultCase{"push", {"--fault", "def:push:0.4,0@1.5"}, "-0.9,-0.9,0", "-0.9,0.9,0", "odometry_jump", "defender"},
        FaultCase{"silence", {"--fault", "att:silence@1.5"}, "-0.9,-0.9,0", "-0.9,0.9,0", "stale_odometry", "attacker"},
        // Heading out of the arena's bottom edge, 0.1 m away: the attacker's turn cannot save it.
        FaultCase{"out_of_arena", {}, "-0.9,0.9,0", "0.9,-1.0,-1.5708", "out_of_arena", "attacker"}),
    [](const ::testing::TestParamInfo<FaultCase>& p) { return std::string(p.param.name); });

// The defender driven by an exported policy and the attacker by the HJ controller on a (coarse) dubins_1v0
// value function file (horizon 2 s, so that beyond 2 s from the destination dV/dth is informative and the
// attacker turns bang-bang; with the full 15 s nearly the whole arena is on the saturated plateau), in an arena whose game frame is shifted by (2, 1) and turned by 0.5 rad from the
// robots' odometry frame. Every logged command is checked against an independent computation from the logged
// game state: the policy's hand formula (linear_policy.hpp) and the bang-bang rule on the value function's
// dV/dth; the logged start state against the game-frame poses the robots were placed at.
TEST_F(BridgeProcesses, PolicyDefenderAgainstTheHjAttackerInARotatedArena) {
  const auto dir = std::filesystem::path(tmp("policy"));
  hjarl::testing::write_linear_policy(dir, 0.3f);
  const auto vf_dir = std::filesystem::path(tmp("vf"));
  std::filesystem::create_directories(vf_dir);
  auto doc = hjarl::config::load_string(R"(
value_functions:
  - name: dubins_1v0
    system: dubins_1v0
    parameters: {speed: 0.22, attacker_max_turn: 1.0, destinations: [[0.6, 0.8, 0.1, 0.3]]}
    grid: {lo: [-1.1, -1.1, -3.141592653589793], hi: [1.1, 1.1, 3.141592653589793], points: [41, 41, 36],
           periodic: [false, false, true]}
    mode: brt
    time: {horizon: 2.0}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
)", "test_bridge");
  const auto vf = hjarl::hj::solve_value_function(hjarl::hj::read_solve_config(doc).value_functions.at(0));
  hjarl::hj::save_value_function(vf, vf_dir);
  hjarl::hj::LocalValueFunction local(vf);

  // Game frame: attacker at (-0.3, -0.4) heading north-east, defender far off at (-0.9, 0.9).
  const hjarl::bridge::ArenaFrame arena{2.0, 1.0, 0.5};
  const hjarl::bridge::Pose2D attacker{-0.3, -0.4, 0.8}, defender{-0.9, 0.9, -1.0};
  const auto odom_pose = [&](const hjarl::bridge::Pose2D& g) {
    const auto p = arena.to_odom(g);
    return std::to_string(p.x) + "," + std::to_string(p.y) + "," + std::to_string(p.yaw);
  };
  start_sim(odom_pose(defender), odom_pose(attacker));
  start_bridge({"--defender", dir.string(), "--attacker", "hj", "--value-function", (vf_dir / "dubins_1v0").string(),
                "--arena", "2.0,1.0,0.5"});
  ASSERT_EQ(bridge_->wait_exit(20s), 0) << bridge_->stderr_text();
  const auto g = games();
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0]["defender"], "policy:hjarl:v7");
  EXPECT_EQ(g[0]["attacker"], "hj_attacker");
  EXPECT_EQ(g[0]["stop_reason"], "game_over");
  const auto& s0 = g[0]["initial_state"];
  EXPECT_NEAR(s0[0].get<double>(), attacker.x, 0.03);
  EXPECT_NEAR(s0[1].get<double>(), attacker.y, 0.03);
  EXPECT_NEAR(s0[3].get<double>(), defender.x, 0.03);
  EXPECT_NEAR(s0[4].get<double>(), defender.y, 0.03);
  EXPECT_NEAR(s0[5].get<double>(), defender.yaw, 0.05);

  const auto& states = g[0]["states"];
  const auto& commands = g[0]["commands"];
  ASSERT_GT(states.size(), 10u);
  int bang_bang = 0;
  hjarl::hj::ValueQueryResult r;
  for (std::size_t k = 0; k + 1 < states.size(); ++k) {
    const auto& s = states[k];
    const double want_d = hjarl::bridge::quantise(
        std::clamp(hjarl::testing::linear_policy_action(s[1].get<double>(), s[4].get<double>(), 0.3), -1.0, 1.0), 1.0);
    EXPECT_NEAR(commands[k][1].get<double>(), want_d, 1e-6) << k;
    EXPECT_DOUBLE_EQ(commands[k][0].get<double>(), 0.22);
    const std::array<double, 3> x3{s[0].get<double>(), s[1].get<double>(), s[2].get<double>()};
    local.query(x3, {}, r);
    const double dv_dth = r.gradients[2];
    if (std::fabs(dv_dth) >= 1e-3) {  // outside the saturated plateau: bang-bang
      EXPECT_DOUBLE_EQ(commands[k][3].get<double>(), dv_dth > 0 ? -1.0 : 1.0) << k;
      ++bang_bang;
    }
    EXPECT_LE(std::fabs(commands[k][3].get<double>()), 1.0);
  }
  EXPECT_GT(bang_bang, 10);
  std::cerr << "game: " << g[0]["outcome"] << " after " << g[0]["duration"] << " s, " << bang_bang << " of "
            << states.size() - 1 << " attacker commands bang-bang\n";
  const auto report = stop_sim();
  for (const auto& [ns, j] : report) EXPECT_EQ(j["last_command"], nlohmann::json({0.0, 0.0})) << ns;
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(vf_dir);
}

// --config: the shipped YAML fills every option not on the command line (the command line wins), through the
// same conversions as the flags; unknown keys and bad values are refused naming the file and key.
TEST(BridgeConfig, YamlFileWithCommandLineOverrides) {
  const std::string cfg = std::string(HJARL_SOURCE_DIR) + "/configs/bridge/tb3_game.yaml";
  ChildProcess ok("hjarl-bridge", {"--config", cfg, "--turn-rate", "0.8", "--attacker-ns", "robot_b", "--dry-run"},
                  tmp("config.err"));
  ASSERT_EQ(ok.wait_exit(10s), 0) << ok.stderr_text();
  const auto j = nlohmann::json::parse(ok.read_line(2s));
  EXPECT_EQ(j["defender_ns"], "tb3_0");      // from the file
  EXPECT_EQ(j["attacker_ns"], "robot_b");    // the command line wins
  EXPECT_DOUBLE_EQ(j["turn_rate"].get<double>(), 0.8);
  EXPECT_EQ(j["attacker"], "hj");
  EXPECT_EQ(j["log"], "results/robot_games.jsonl");
  // attacker_start [-0.9, 0.2, 0]: the odometry frame's origin is the arena point (-0.9, 0.2), so the arena
  // centre sits at (0.9, -0.2) of that frame.
  EXPECT_NEAR(j["attacker_frame"][0].get<double>(), 0.9, 1e-12);
  EXPECT_NEAR(j["attacker_frame"][1].get<double>(), -0.2, 1e-12);

  const std::string bad = tmp("bad.yaml");
  std::ofstream(bad) << "bridge:\n  turn_rat: 1.0\n";
  ChildProcess typo("hjarl-bridge", {"--config", bad, "--dry-run"}, tmp("bad.err"));
  EXPECT_EQ(typo.wait_exit(10s), 1);
  EXPECT_NE(typo.stderr_text().find("bridge.turn_rat: unknown key (did you mean \"turn_rate\"?)"), std::string::npos)
      << typo.stderr_text();
  std::ofstream(bad) << "bridge:\n  turn_rate: 3.0\n";
  ChildProcess high("hjarl-bridge", {"--config", bad, "--dry-run"}, tmp("bad.err"));
  EXPECT_EQ(high.wait_exit(10s), 1);
  EXPECT_NE(high.stderr_text().find("--turn-rate 3: must be in (0, 2.84]"), std::string::npos) << high.stderr_text();
  std::filesystem::remove(bad);
}
