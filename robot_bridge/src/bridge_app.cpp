#include "hjarl/bridge/bridge_app.hpp"

#include <array>
#include <chrono>
#include <condition_variable>
#include <fstream>
#include <iostream>
#include <mutex>
#include <thread>

#include <spdlog/spdlog.h>

#include "hjarl/bridge/ros2_wire.hpp"
#include "hjarl/dds/endpoint.hpp"
#include "hjarl/dds/message_types.hpp"

namespace hjarl::bridge {

namespace {

using Twist = geometry_msgs::msg::Twist;
using Odometry = nav_msgs::msg::Odometry;

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Sends zero and waits for the robot's reader to acknowledge it: a reliable sample still in the writer's
// queue when the writer is deleted may never arrive, and the robot would drive on.
void send_zero_and_wait(dds::Writer<Twist>& w) {
  const Twist zero = twist_of({});
  w.write(zero);
  w.get().wait_for_acknowledgments(eprosima::fastrtps::Duration_t(1, 0));
}

}  // namespace

BridgeApp::BridgeApp(BridgeOptions options) : options_(std::move(options)) {
  auto& g = options_.game;
  g.game.defender_max_turn = g.defender_limits.max_angular;
  g.game.attacker_max_turn = g.attacker_limits.max_angular;
  g.game.speed = std::min(g.game.speed, g.defender_limits.max_linear);
  if (options_.defender == "pursuit") {
    defender_ = std::make_unique<PursuitDefender>(g.defender_limits.max_angular);
  } else {
    try {
      defender_ = std::make_unique<PolicyDefender>(options_.defender, g.defender_limits.max_angular, g.game.arena_half_width);
    } catch (const std::exception& e) {
      throw std::runtime_error("--defender " + options_.defender + ": " + e.what());
    }
  }
  if (options_.attacker == "hj") {
    if (options_.value_function.empty())
      throw std::invalid_argument("--attacker hj needs --value-function FILE (dubins_1v0, configs/dubins_game.yaml)");
    try {
      attacker_ = make_hj_attacker(options_.value_function, g.game);
    } catch (const std::exception& e) {
      throw std::runtime_error("--value-function " + options_.value_function.string() + ": " + e.what());
    }
  } else if (options_.attacker == "scripted") {
    attacker_ = make_scripted_attacker(g.game);
  } else if (options_.attacker != "manual") {
    throw std::invalid_argument("--attacker " + options_.attacker + ": expected hj, scripted or manual");
  }
  if (!(options_.rate > 0 && options_.rate <= 1000)) throw std::invalid_argument("--rate must be in (0, 1000] Hz");
  if (options_.games < 1) throw std::invalid_argument("--games must be at least 1");
  if (normalise_namespace(options_.defender_ns) == normalise_namespace(options_.attacker_ns))
    throw std::invalid_argument("--defender-ns and --attacker-ns are both \"" + options_.defender_ns +
                                "\": the robots need their own topics");
  if (!options_.starts.empty()) options_.games = static_cast<int>(options_.starts.size());
}

BridgeApp::~BridgeApp() = default;

int BridgeApp::run() {
  const bool manual = attacker_ == nullptr;
  GameRunner runner(options_.game, std::move(defender_), std::move(attacker_));
  const auto require_start = [&](int game) {
    if (options_.starts.empty()) return;
    GameRunner::RequiredStart r;
    r.state = options_.starts[static_cast<std::size_t>(game - 1)];
    r.tolerance_xy = options_.start_tolerance_xy;
    r.tolerance_heading = options_.start_tolerance_heading;
    runner.require_start(r);
  };
  require_start(1);
  std::mutex mutex;
  // Before any DDS entity exists: a bad path must fail before a robot could be commanded.
  std::ofstream log(options_.log_path, std::ios::app);
  if (!log) throw std::runtime_error("--log " + options_.log_path.string() + ": cannot open for appending");

  dds::ParticipantOptions po;
  po.domain_id = options_.domain_id;
  po.name = "hjarl-bridge";
  po.transport = options_.transport;
  po.profiles_file = options_.profiles_file;
  dds::Participant participant(po);

  const std::string names[2] = {options_.defender_ns, options_.attacker_ns};
  const ArenaFrame frames[2] = {options_.defender_frame, options_.attacker_frame};
  std::unique_ptr<dds::Writer<Twist>> cmd[2];
  cmd[kDefender] = std::make_unique<dds::Writer<Twist>>(participant, ros2_topic(names[kDefender], "cmd_vel"),
                                                        dds::TopicKind::ros2_default);
  if (!manual)
    cmd[kAttacker] = std::make_unique<dds::Writer<Twist>>(participant, ros2_topic(names[kAttacker], "cmd_vel"),
                                                          dds::TopicKind::ros2_default);
  // Ticks follow the odometry: a tick runs as soon as both robots have reported since the last one (but not
  // sooner than 0.8 periods after it, so faster odometry does not speed the game's clock up), and at the
  // latest 1.5 periods after the last tick (so staleness is still checked when odometry stops; a deadline of
  // exactly one period loses the lock on 20 Hz odometry to jitter and then commands from 50 ms old readings).
  // This keeps the command's latency to the processing time instead of up to a period.
  std::condition_variable reported;
  std::array<bool, 2> fresh{false, false};
  std::unique_ptr<dds::Reader<Odometry>> odom[2];
  for (int robot : {kDefender, kAttacker}) {
    odom[robot] = std::make_unique<dds::Reader<Odometry>>(
        participant, ros2_topic(names[robot], "odom"), dds::TopicKind::ros2_default,
        [&, robot](Odometry& m, const dds::SampleInfo&) {
          const OdometryReading r = reading_from_odometry(m, frames[robot], steady_seconds());
          std::lock_guard lock(mutex);
          runner.on_reading(robot, r);
          fresh[static_cast<std::size_t>(robot)] = true;
          if (fresh[0] && fresh[1]) reported.notify_one();
        });
  }
  // std_msgs/Bool: true stops both robots (latched); false changes nothing.
  std::atomic<bool> estop{false};
  dds::Reader<std_msgs::msg::Bool> estop_reader(participant, options_.estop_topic, dds::TopicKind::ros2_default,
                                                [&](std_msgs::msg::Bool& m, const dds::SampleInfo&) {
                                                  if (estop_requested(m)) estop.store(true);
                                                });

  spdlog::info("bridge: defender {} on {}, attacker {} on {}, domain {}, {} Hz, games to {}",
               runner.record().defender.empty() ? options_.defender : runner.record().defender,
               ros2_topic(names[kDefender], "odom"), manual ? "manual" : options_.attacker,
               ros2_topic(names[kAttacker], "odom"), participant.domain_id(), options_.rate, options_.log_path.string());

  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / options_.rate));
  const auto min_interval = period * 4 / 5;
  auto last_tick = std::chrono::steady_clock::now();
  const double started = steady_seconds();
  double waiting_since = started, finished_at = 0.0;
  int games_done = 0, exit_code = kExitGamesPlayed;
  bool estop_reported = false;
  std::string waiting_reported;
  try {
    for (;;) {
      std::this_thread::sleep_until(last_tick + min_interval);
      TickOutput out;
      double now = 0.0;
      {
        std::unique_lock lock(mutex);
        reported.wait_until(lock, last_tick + period * 3 / 2, [&] { return fresh[0] && fresh[1]; });
        last_tick = std::chrono::steady_clock::now();
        now = steady_seconds();
        fresh = {false, false};
        if (estop.load()) runner.trip(StopReason::estop);
        if (stop_requested_.load()) runner.trip(StopReason::shutdown);
        out = runner.tick(now);
      }
      if (out.send) {
        cmd[kDefender]->write(twist_of(out.defender));
        if (cmd[kAttacker]) cmd[kAttacker]->write(twist_of(out.attacker));
      }

      if (estop.load() && !estop_reported) {
        spdlog::warn("bridge: e-stop on {}: both robots stopped, latched until restart", options_.estop_topic);
        estop_reported = true;
      }
      if (out.game_ended) {
        const GameRecord& rec = runner.record();
        log << rec.to_json().dump() << '\n' << std::flush;
        double age_sum = 0, age_max = 0;
        for (const auto& s : rec.steps)
          for (double a : s.odometry_age) age_sum += a, age_max = std::max(age_max, a);
        const double age_mean = rec.steps.empty() ? 0.0 : age_sum / (2.0 * static_cast<double>(rec.steps.size()));
        nlohmann::json summary = {{"game", rec.game},           {"outcome", rec.outcome},
                                  {"stop_reason", std::string(stop_reason_name(rec.stop_reason))},
                                  {"stop_robot", std::string(robot_name(rec.stop_robot))},
                                  {"steps", rec.steps.size()},  {"duration", rec.duration},
                                  {"initial_state", rec.initial_state}, {"final_state", rec.steps.back().state},
                                  {"odometry_age_mean", age_mean}, {"odometry_age_max", age_max}};
        std::cout << summary.dump() << std::endl;
        if (rec.stop_reason != StopReason::game_over) {
          spdlog::warn("bridge: game {} aborted: {} ({}); robots stopped", rec.game, stop_reason_name(rec.stop_reason),
                       robot_name(rec.stop_robot));
          exit_code = kExitSafetyStop;
        } else {
          spdlog::info("bridge: game {} over: {} after {:.2f} s", rec.game, rec.outcome, rec.duration);
        }
        ++games_done;
        finished_at = now;
      }
      if (runner.phase() == Phase::finished) {
        const bool aborted = runner.record().stop_reason != StopReason::game_over;
        if (stop_requested_.load() || estop.load() || aborted || games_done >= options_.games) {
          if (games_done < options_.games && exit_code == kExitGamesPlayed) exit_code = kExitSafetyStop;
          break;
        }
        if (now - finished_at >= options_.pause_between_games) {
          std::lock_guard lock(mutex);  // the odometry callbacks read the runner's phase
          runner.next_game();
          require_start(runner.record().game);
          waiting_since = now;
        }
      } else if (runner.phase() == Phase::waiting) {
        std::string why;
        {
          std::lock_guard lock(mutex);
          why = runner.waiting_for();
        }
        if (why != waiting_reported) {
          if (!why.empty()) spdlog::warn("bridge: game {} cannot start: {}; waiting", runner.record().game, why);
          waiting_reported = why;
        }
        if (now - waiting_since > options_.start_timeout) {
          if (!why.empty())
            spdlog::error("bridge: no valid start state within {} s: {}", options_.start_timeout, why);
          else
            spdlog::error("bridge: no fresh odometry from both robots within {} s (defender {}: {} writer(s), attacker {}: "
                          "{} writer(s) matched)", options_.start_timeout, ros2_topic(names[kDefender], "odom"),
                          odom[kDefender]->matched(), ros2_topic(names[kAttacker], "odom"), odom[kAttacker]->matched());
          exit_code = kExitNoOdometry;
          break;
        }
      }
    }
  } catch (const std::exception& e) {
    // Whatever failed (a controller, the log), the robots must not drive on: zero first, then report.
    spdlog::error("bridge: {}; stopping the robots", e.what());
    for (auto& w : cmd)
      if (w) send_zero_and_wait(*w);
    throw;
  }
  // Zero for every commanded robot, acknowledged, before the writers disappear.
  for (auto& w : cmd)
    if (w) send_zero_and_wait(*w);
  for (auto& r : odom) r.reset();  // no more callbacks into runner
  return exit_code;
}

}  // namespace hjarl::bridge
