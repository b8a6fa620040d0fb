#include "hjarl/bridge/game.hpp"

#include <cmath>
#include <cstdio>

#include "hjarl/sim/reach_avoid_sig.hpp"

namespace hjarl::bridge {

sim::Outcome referee(const sim::ReachAvoidDubinsConfig& game, const GameState& s, double elapsed) {
  if (sim::in_destination(game.destinations, s[0], s[1])) return sim::Outcome::attacker_arrived;
  if (std::hypot(s[0] - s[3], s[1] - s[4]) <= game.capture_radius) return sim::Outcome::captured;
  // A small tolerance: 300 ticks of 0.05 s are 15 s, not 14.999999.
  if (elapsed >= game.max_steps * game.dt - 1e-9) return sim::Outcome::time_limit;
  return sim::Outcome::running;
}

std::string start_problem(const sim::ReachAvoidDubinsConfig& game, const GameState& s) {
  const double h = game.arena_half_width;
  for (int i : {0, 1, 3, 4})
    if (std::fabs(s[static_cast<std::size_t>(i)]) > h)
      return std::string(i < 3 ? "the attacker" : "the defender") + " is outside the arena";
  if (sim::in_destination(game.destinations, s[0], s[1])) return "the attacker is in the destination";
  if (std::hypot(s[0] - s[3], s[1] - s[4]) <= game.capture_radius) return "the robots are within capture range";
  return "";
}

nlohmann::json GameRecord::to_json() const {
  nlohmann::json times = nlohmann::json::array(), states = nlohmann::json::array(),
                 commands = nlohmann::json::array(), ages = nlohmann::json::array();
  for (const auto& s : steps) {
    times.push_back(s.t);
    states.push_back(s.state);
    commands.push_back({s.defender.linear, s.defender.angular, s.attacker.linear, s.attacker.angular});
    ages.push_back(s.odometry_age);
  }
  return {{"game", game},
          {"defender", defender},
          {"attacker", attacker},
          {"initial_state", initial_state},
          {"outcome", outcome},
          {"stop_reason", std::string(stop_reason_name(stop_reason))},
          {"stop_robot", std::string(robot_name(stop_robot))},
          {"length", steps.size()},
          {"duration", duration},
          {"state_names", {"xA", "yA", "thA", "xD", "yD", "thD"}},
          {"command_names", {"defender_linear", "defender_angular", "attacker_linear", "attacker_angular"}},
          {"times", times},
          {"states", states},
          {"commands", commands},
          {"odometry_age", ages}};
}

GameRunner::GameRunner(GameConfig config, std::unique_ptr<TurnController> defender,
                       std::unique_ptr<TurnController> attacker, int game_number)
    : config_(std::move(config)), defender_(std::move(defender)), attacker_(std::move(attacker)),
      supervisor_(config_.safety) {
  config_.defender_limits.validate();
  config_.attacker_limits.validate();
  if (!defender_) throw std::invalid_argument("GameRunner: a defender controller is required");
  record_.game = game_number;
}

void GameRunner::next_game() {
  const int n = record_.game + 1;
  record_ = GameRecord{};
  record_.game = n;
  phase_ = Phase::waiting;
  pending_trip_ = StopReason::none;
  settle_since_ = -1.0;
  waiting_since_ = -1.0;
}

void GameRunner::on_reading(int robot, const OdometryReading& r) {
  if (r.valid) latest_[static_cast<std::size_t>(robot)] = r;
  // While playing every reading is checked as it arrives, so a jump between two ticks is not missed.
  if (phase_ == Phase::playing) supervisor_.on_reading(robot, r);
}

std::string GameRunner::away_from_start(const GameState& s, double now) {
  const RequiredStart& r = *required_;
  for (int robot : {kAttacker, kDefender}) {
    const std::size_t i = robot == kAttacker ? 0 : 3;
    const double off = std::hypot(s[i] - r.state[i], s[i + 1] - r.state[i + 1]);
    const double turn = std::fabs(wrap_angle(s[i + 2] - r.state[i + 2]));
    if (off > r.tolerance_xy || turn > r.tolerance_heading) {
      settle_since_ = -1.0;
      char buf[200];
      std::snprintf(buf, sizeof buf, "the %s is %.2f m and %.2f rad from its start (%.2f, %.2f, %.2f)",
                    std::string(robot_name(robot)).c_str(), off, turn, r.state[i], r.state[i + 1], r.state[i + 2]);
      return buf;
    }
  }
  const bool moved = settle_since_ >= 0 && (std::hypot(s[0] - settle_state_[0], s[1] - settle_state_[1]) > 0.02 ||
                                            std::hypot(s[3] - settle_state_[3], s[4] - settle_state_[4]) > 0.02);
  if (settle_since_ < 0 || moved) {
    settle_since_ = now;
    settle_state_ = s;
  }
  if (now - settle_since_ < r.settle) return "the robots are at their starts, settling";
  return "";
}

GameState GameRunner::current_state() const {
  const Pose2D& a = latest_[kAttacker]->pose;
  const Pose2D& d = latest_[kDefender]->pose;
  return {a.x, a.y, a.yaw, d.x, d.y, d.yaw};
}

void GameRunner::finish(double now) {
  phase_ = Phase::finished;
  record_.stop_reason = supervisor_.reason();
  record_.stop_robot = supervisor_.robot();
  record_.duration = now - start_;
  if (record_.outcome.empty()) record_.outcome = "aborted";
}

TickOutput GameRunner::tick(double now) {
  TickOutput out;
  out.send_attacker = attacker_ != nullptr;
  if (phase_ == Phase::waiting) {
    if (pending_trip_ != StopReason::none) {
      // Stopped before a game began (e-stop, shutdown): nothing to record.
      phase_ = Phase::finished;
      out.phase = phase_;
      return out;
    }
    if (waiting_since_ < 0) waiting_since_ = now;
    out.send = now - waiting_since_ < kWaitingZeroSeconds;
    const auto fresh = [&](int robot) {
      const auto& r = latest_[static_cast<std::size_t>(robot)];
      return r && now - r->receive_time <= config_.safety.stale_after;
    };
    if (!fresh(kDefender) || !fresh(kAttacker)) {
      waiting_for_.clear();
      out.phase = phase_;
      return out;  // zero commands
    }
    const GameState s0 = current_state();
    waiting_for_ = start_problem(config_.game, s0);
    if (waiting_for_.empty() && required_) waiting_for_ = away_from_start(s0, now);
    if (!waiting_for_.empty()) {
      out.phase = phase_;
      return out;
    }
    phase_ = Phase::playing;
    out.send = true;
    start_ = now;
    supervisor_.reset(now);
    for (int robot : {kDefender, kAttacker}) supervisor_.on_reading(robot, *latest_[static_cast<std::size_t>(robot)]);
    record_.defender = defender_->name();
    record_.attacker = attacker_ ? attacker_->name() : "manual";
    record_.initial_state = current_state();
  }
  if (phase_ == Phase::finished) {
    out.phase = phase_;
    return out;
  }
  // playing
  if (pending_trip_ != StopReason::none) supervisor_.trip(pending_trip_);
  supervisor_.check(now);
  const GameState s = current_state();
  if (!supervisor_.stopped()) {
    const sim::Outcome o = referee(config_.game, s, now - start_);
    if (o != sim::Outcome::running) {
      record_.outcome = std::string(sim::outcome_name(o));
      supervisor_.trip(StopReason::game_over);
    }
  }
  GameStep step;
  step.t = now - start_;
  step.state = s;
  for (int robot : {kDefender, kAttacker})
    step.odometry_age[static_cast<std::size_t>(robot)] = now - latest_[static_cast<std::size_t>(robot)]->receive_time;
  if (supervisor_.stopped()) {
    finish(now);
    record_.steps.push_back(step);  // the final state, with the zero commands that stop the robots
    out.phase = phase_;
    out.game_ended = true;
    return out;
  }
  const double speed = config_.game.speed;
  step.defender = clamp_and_quantise({speed, defender_->turn(s)}, config_.defender_limits);
  if (attacker_) step.attacker = clamp_and_quantise({speed, attacker_->turn(s)}, config_.attacker_limits);
  record_.steps.push_back(step);
  out.defender = step.defender;
  out.attacker = step.attacker;
  out.phase = phase_;
  return out;
}

}  // namespace hjarl::bridge
