#include "hjarl/sim/pendulum.hpp"

#include <cmath>

#include "env_checks.hpp"

namespace hjarl::sim {

namespace {
constexpr const char* kName = "pendulum";
constexpr double kPi = 3.14159265358979323846;

// Gymnasium's angle_normalize: ((x + pi) % (2 pi)) - pi with Python's floored modulo.
double angle_normalize(double x) {
  const double two_pi = 2.0 * kPi;
  double r = std::fmod(x + kPi, two_pi);
  if (r < 0) r += two_pi;
  return r - kPi;
}
}  // namespace

PendulumConfig read_pendulum_config(const config::Node& node) {
  PendulumConfig c;
  c.g = node.get_positive("g", c.g);
  c.m = node.get_positive("m", c.m);
  c.l = node.get_positive("l", c.l);
  c.dt = node.get_positive("dt", c.dt);
  c.max_speed = node.get_positive("max_speed", c.max_speed);
  c.max_torque = node.get_positive("max_torque", c.max_torque);
  c.max_steps = node.get_in_range("max_steps", 1, 100000000, c.max_steps);
  c.disturbance_bound = node.get_positive("disturbance_bound", c.disturbance_bound);
  return c;
}

Pendulum::Pendulum(const PendulumConfig& config) : config_(config) {
  if (!(config.g > 0 && config.m > 0 && config.l > 0 && config.dt > 0 && config.max_speed > 0 &&
        config.max_torque > 0 && config.max_steps > 0 && config.disturbance_bound > 0))
    throw std::invalid_argument("pendulum: g, m, l, dt, max_speed, max_torque, max_steps and disturbance_bound must be positive");
  spec_.name = kName;
  spec_.observation = BoxSpec{{"cos_th", "sin_th", "thdot"}, {-1.0, -1.0, -config.max_speed}, {1.0, 1.0, config.max_speed}};
  spec_.action = BoxSpec{{"torque"}, {-config.max_torque}, {config.max_torque}};
  spec_.max_steps = config.max_steps;
  spec_.control_dt = config.dt;
  spec_.adversary.task = kName;
  spec_.adversary.state = BoxSpec{{"th", "thdot"}, {-kPi, -config.max_speed}, {kPi, config.max_speed}};
  spec_.adversary.disturbance = BoxSpec{{"torque_d"}, {-config.disturbance_bound}, {config.disturbance_bound}};
  spec_.adversary.observation_dim = 3;
}

void Pendulum::observe(std::span<float> observation) const {
  observation[0] = static_cast<float>(std::cos(state_[0]));
  observation[1] = static_cast<float>(std::sin(state_[0]));
  observation[2] = static_cast<float>(state_[1]);
}

void Pendulum::reset(RandomStream& rng, std::span<float> observation) {
  detail::check_size(kName, "observation", observation, 3);
  state_[0] = rng.uniform(-kPi, kPi);
  state_[1] = rng.uniform(-1.0, 1.0);
  steps_ = 0;
  done_ = false;
  observe(observation);
  observe(observation_);
  if (disturbance_) disturbance_->reset(rng);
}

void Pendulum::set_state(std::span<const double> state, std::span<float> observation) {
  detail::check_finite_state(kName, state, 2);
  detail::check_size(kName, "observation", observation, 3);
  state_ = {state[0], state[1]};
  observe(observation);
  observe(observation_);
}

StepResult Pendulum::step(std::span<const float> action, std::span<float> observation) {
  detail::check_running(kName, done_);
  detail::check_size(kName, "action", action, 1);
  detail::check_size(kName, "observation", observation, 3);
  const double th = state_[0], thdot = state_[1];
  const double u = detail::clip(static_cast<double>(action[0]), -config_.max_torque, config_.max_torque);
  if (disturbance_) {
    adversary_state_ = {angle_normalize(th), thdot};
    DisturbanceQuery q{adversary_state_, observation_, steps_, steps_ * config_.dt};
    disturbance_->disturbance(q, command_);
  } else {
    command_[0] = 0.0;
  }
  const double d = detail::clip(command_[0], -config_.disturbance_bound, config_.disturbance_bound);
  const double costs = angle_normalize(th) * angle_normalize(th) + 0.1 * thdot * thdot + 0.001 * (u * u);
  const double g = config_.g, m = config_.m, l = config_.l, dt = config_.dt;
  double newthdot = thdot + (3.0 * g / (2.0 * l) * std::sin(th) + 3.0 / (m * l * l) * (u + d)) * dt;
  newthdot = std::clamp(newthdot, -config_.max_speed, config_.max_speed);
  state_ = {th + newthdot * dt, newthdot};
  ++steps_;

  StepResult r;
  r.reward = -costs;
  if (steps_ >= config_.max_steps) {
    r.truncated = true;
    r.info.outcome = Outcome::time_limit;
  }
  r.info.disturbance_level = disturbance_ ? disturbance_->level() : NAN;
  done_ = r.truncated;
  observe(observation);
  observe(observation_);
  return r;
}

}  // namespace hjarl::sim
