#include "hjarl/sim/reach_avoid_dubins.hpp"

#include <cmath>

#include "env_checks.hpp"
#include "hjarl/sim/reach_avoid_sig.hpp"

namespace hjarl::sim {

namespace {
constexpr const char* kName = "reach_avoid_dubins";
constexpr double kPi = 3.14159265358979323846;
}  // namespace

ReachAvoidDubinsConfig read_reach_avoid_dubins_config(const config::Node& node) {
  ReachAvoidDubinsConfig c;
  c.speed = node.get_positive("speed", c.speed);
  c.attacker_max_turn = node.get_positive("attacker_max_turn", c.attacker_max_turn);
  c.defender_max_turn = node.get_positive("defender_max_turn", c.defender_max_turn);
  c.capture_radius = node.get_positive("capture_radius", c.capture_radius);
  c.destinations = read_destinations(node, "destinations", c.destinations);
  c.dt = node.get_positive("dt", c.dt);
  c.max_steps = node.get_in_range("max_steps", 1, 100000000, c.max_steps);
  c.arena_half_width = node.get_positive("arena_half_width", c.arena_half_width);
  c.spawn_half_width = node.get_positive("spawn_half_width", c.spawn_half_width);
  if (c.spawn_half_width > c.arena_half_width) node.at("spawn_half_width").fail("must not exceed arena_half_width");
  c.capture_reward = node.get<double>("capture_reward", c.capture_reward);
  c.arrival_penalty = node.get<double>("arrival_penalty", c.arrival_penalty);
  return c;
}

void dubins_arc(double& x, double& y, double& th, double v, double w, double dt) {
  const double th1 = th + w * dt;
  // Below |w dt| ~ 1e-9 the arc formula loses every digit to cancellation; the straight segment is then
  // exact to double precision (the arc's deviation is v w dt^2 / 2).
  if (std::fabs(w * dt) < 1e-9) {
    x += v * dt * std::cos(th);
    y += v * dt * std::sin(th);
  } else {
    x += v / w * (std::sin(th1) - std::sin(th));
    y -= v / w * (std::cos(th1) - std::cos(th));
  }
  th = detail::wrap_angle(th1);
}

ReachAvoidDubins::ReachAvoidDubins(const ReachAvoidDubinsConfig& config) : config_(config) {
  if (!(config.speed > 0 && config.attacker_max_turn > 0 && config.defender_max_turn > 0 && config.capture_radius > 0 &&
        config.dt > 0 && config.max_steps > 0 && config.spawn_half_width > 0 &&
        config.spawn_half_width <= config.arena_half_width && !config.destinations.empty()))
    throw std::invalid_argument(std::string(kName) + ": speed, turn rates, capture_radius, dt, max_steps and "
                                "half-widths must be positive, spawn_half_width <= arena_half_width, and at least "
                                "one destination given");
  const double m = config.arena_half_width;
  BoxSpec obs;
  obs.names = {"xA", "yA", "thA", "xD", "yD", "thD"};
  obs.low = {-m, -m, -kPi, -m, -m, -kPi};
  obs.high = {m, m, kPi, m, m, kPi};
  spec_.name = kName;
  spec_.observation = obs;
  spec_.action = BoxSpec{{"turn_D"}, {-1.0}, {1.0}};
  spec_.max_steps = config.max_steps;
  spec_.control_dt = config.dt;
  spec_.adversary.task = kName;
  spec_.adversary.state = obs;
  spec_.adversary.disturbance = BoxSpec{{"turn_A"}, {-config.attacker_max_turn}, {config.attacker_max_turn}};
  spec_.adversary.observation_dim = 6;
}

void ReachAvoidDubins::observe(std::span<float> observation) const {
  for (int i = 0; i < 6; ++i) observation[i] = static_cast<float>(state_[i]);
}

void ReachAvoidDubins::reset(RandomStream& rng, std::span<float> observation) {
  detail::check_size(kName, "observation", observation, 6);
  const double s = config_.spawn_half_width;
  do {
    state_[0] = rng.uniform(-s, s);
    state_[1] = rng.uniform(-s, s);
  } while (in_destination(config_.destinations, state_[0], state_[1]));
  state_[2] = rng.uniform(-kPi, kPi);
  do {
    state_[3] = rng.uniform(-s, s);
    state_[4] = rng.uniform(-s, s);
  } while (std::hypot(state_[0] - state_[3], state_[1] - state_[4]) < config_.capture_radius);
  state_[5] = rng.uniform(-kPi, kPi);
  steps_ = 0;
  done_ = false;
  attacker_turn_ = 0.0;
  observe(observation);
  observe(observation_);
  if (disturbance_) disturbance_->reset(rng);
}

void ReachAvoidDubins::set_state(std::span<const double> state, std::span<float> observation) {
  detail::check_finite_state(kName, state, 6);
  detail::check_size(kName, "observation", observation, 6);
  for (int i = 0; i < 6; ++i) state_[i] = state[i];
  state_[2] = detail::wrap_angle(state_[2]);
  state_[5] = detail::wrap_angle(state_[5]);
  observe(observation);
  observe(observation_);
}

StepResult ReachAvoidDubins::step(std::span<const float> action, std::span<float> observation) {
  detail::check_running(kName, done_);
  detail::check_size(kName, "action", action, 1);
  detail::check_size(kName, "observation", observation, 6);
  const double wd = config_.defender_max_turn * detail::clip(action[0], -1.0, 1.0);
  if (disturbance_) {
    DisturbanceQuery q{state_, observation_, steps_, steps_ * config_.dt};
    disturbance_->disturbance(q, command_);
  } else {
    command_[0] = 0.0;
  }
  const double wa = detail::clip(command_[0], -config_.attacker_max_turn, config_.attacker_max_turn);
  attacker_turn_ = wa;
  const double m = config_.arena_half_width;
  dubins_arc(state_[0], state_[1], state_[2], config_.speed, wa, config_.dt);
  dubins_arc(state_[3], state_[4], state_[5], config_.speed, wd, config_.dt);
  for (const int i : {0, 1, 3, 4}) state_[i] = std::clamp(state_[i], -m, m);
  ++steps_;

  StepResult r;
  const double distance = std::hypot(state_[0] - state_[3], state_[1] - state_[4]);
  r.reward = -distance;
  if (in_destination(config_.destinations, state_[0], state_[1])) {
    r.reward -= config_.arrival_penalty;
    r.terminated = true;
    r.info.outcome = Outcome::attacker_arrived;
  } else if (distance <= config_.capture_radius) {
    r.reward += config_.capture_reward;
    r.terminated = true;
    r.info.outcome = Outcome::captured;
  } else if (steps_ >= config_.max_steps) {
    r.truncated = true;
    r.info.outcome = Outcome::time_limit;
  }
  r.info.disturbance_level = disturbance_ ? disturbance_->level() : NAN;
  done_ = r.terminated || r.truncated;
  observe(observation);
  observe(observation_);
  return r;
}

}  // namespace hjarl::sim
