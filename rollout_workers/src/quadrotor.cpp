#include "hjarl/sim/quadrotor.hpp"

#include <cmath>

#include "env_checks.hpp"

namespace hjarl::sim {

namespace {
constexpr const char* kName = "quadrotor";
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

std::array<double, 3> read_triple(const config::Node& node, std::string_view key, std::array<double, 3> value,
                                  bool allow_zero) {
  if (!node.has(key)) return value;
  const auto v = node.get<std::vector<double>>(key);
  if (v.size() != 3) node.at(key).fail("expected three numbers [x, y, z]");
  for (const double x : v)
    if (allow_zero ? !(x >= 0) : !(x > 0)) node.at(key).fail(allow_zero ? "entries must be >= 0" : "entries must be > 0");
  return {v[0], v[1], v[2]};
}
}  // namespace

QuadrotorConfig read_quadrotor_config(const config::Node& node) {
  QuadrotorConfig c;
  auto& p = c.params;
  p.mass = node.get_positive("mass", p.mass);
  p.arm = node.get_positive("arm", p.arm);
  const auto inertia = read_triple(node, "inertia", {p.ixx, p.iyy, p.izz}, false);
  p.ixx = inertia[0];
  p.iyy = inertia[1];
  p.izz = inertia[2];
  p.g = node.get_positive("g", p.g);
  p.thrust_to_weight = node.get_positive("thrust_to_weight", p.thrust_to_weight);
  if (p.thrust_to_weight <= 1.0) node.at("thrust_to_weight").fail("must exceed 1 (the motors could not lift the body)");
  p.yaw_torque_per_newton = node.get<double>("yaw_torque_per_newton", p.yaw_torque_per_newton);
  p.yaw_torque_offset = node.get<double>("yaw_torque_offset", p.yaw_torque_offset);
  c.physics_dt = node.get_positive("physics_dt", c.physics_dt);
  c.control_substeps = node.get_in_range("control_substeps", 1, 1000, c.control_substeps);
  c.max_steps = node.get_in_range("max_steps", 1, 100000000, c.max_steps);
  if (auto integ = node.optional_child("integrator")) {
    const std::string kind = integ->get_enum("kind", {"rk4", "arkode_rk4", "arkode_erk"}, "rk4");
    c.integrator.kind = integrator_kind(kind);
    c.integrator.substeps = integ->get_in_range("substeps", 1, 10000, c.integrator.substeps);
    c.integrator.relative_tolerance = integ->get_positive("relative_tolerance", c.integrator.relative_tolerance);
    c.integrator.absolute_tolerance = integ->get_positive("absolute_tolerance", c.integrator.absolute_tolerance);
    integ->finish();
  }
  c.disturbance_bound = read_triple(node, "disturbance_bound", c.disturbance_bound, true);
  c.yaw_disturbance = node.get<bool>("yaw_disturbance", c.yaw_disturbance);
  const auto goal = node.get<std::vector<double>>("goal", {c.goal[0], c.goal[1], c.goal[2]});
  if (goal.size() != 3) node.at("goal").fail("expected three numbers [x, y, z]");
  c.goal = {goal[0], goal[1], goal[2]};
  c.crash_penalty = node.get<double>("crash_penalty", c.crash_penalty);
  c.max_tilt = node.get_in_range("max_tilt_deg", 0.0, 90.0, c.max_tilt / kDeg) * kDeg;
  c.max_rate = node.get_positive("max_rate_deg_s", c.max_rate / kDeg) * kDeg;
  c.min_altitude = node.get<double>("min_altitude", c.min_altitude);
  c.init_position = node.get_in_range("init_position", 0.0, 100.0, c.init_position);
  c.init_tilt = node.get_in_range("init_tilt_deg", 0.0, 89.0, c.init_tilt / kDeg) * kDeg;
  c.init_yaw = node.get_in_range("init_yaw_deg", 0.0, 180.0, c.init_yaw / kDeg) * kDeg;
  c.init_velocity = node.get_in_range("init_velocity", 0.0, 100.0, c.init_velocity);
  c.init_tilt_rate = node.get_in_range("init_tilt_rate_deg_s", 0.0, 1e5, c.init_tilt_rate / kDeg) * kDeg;
  c.init_yaw_rate = node.get_in_range("init_yaw_rate_deg_s", 0.0, 1e5, c.init_yaw_rate / kDeg) * kDeg;
  return c;
}

Quadrotor::Quadrotor(const QuadrotorConfig& config) : config_(config) {
  const auto& p = config.params;
  if (!(p.mass > 0 && p.arm > 0 && p.ixx > 0 && p.iyy > 0 && p.izz > 0 && p.g > 0 && p.thrust_to_weight > 1 &&
        config.physics_dt > 0 && config.control_substeps >= 1 && config.max_steps >= 1))
    throw std::invalid_argument("quadrotor: mass, arm, inertias, g, physics_dt must be > 0, thrust_to_weight > 1, "
                                "control_substeps and max_steps >= 1");
  for (const double b : config.disturbance_bound)
    if (!(b >= 0)) throw std::invalid_argument("quadrotor: disturbance_bound entries must be >= 0");
  integrator_ = make_integrator(*this, config.integrator);

  spec_.name = kName;
  const double inf = INFINITY;
  spec_.observation.names = {"x", "y", "z", "qw", "qx", "qy", "qz", "vx", "vy", "vz", "p", "q", "r",
                             "a0", "a1", "a2", "a3"};
  spec_.observation.low.assign(17, -inf);
  spec_.observation.high.assign(17, inf);
  for (int i = 3; i < 7; ++i) spec_.observation.low[i] = -1.0, spec_.observation.high[i] = 1.0;
  for (int i = 13; i < 17; ++i) spec_.observation.low[i] = -1.0, spec_.observation.high[i] = 1.0;
  spec_.action = BoxSpec{{"motor0", "motor1", "motor2", "motor3"}, {-1, -1, -1, -1}, {1, 1, 1, 1}};
  spec_.max_steps = config.max_steps;
  spec_.control_dt = config.physics_dt * config.control_substeps;
  spec_.adversary.task = kName;
  spec_.adversary.state = BoxSpec{{"phi", "theta", "psi", "p", "q", "r"},
                                  {-kPi, -kPi / 2, -kPi, -config.max_rate, -config.max_rate, -config.max_rate},
                                  {kPi, kPi / 2, kPi, config.max_rate, config.max_rate, config.max_rate}};
  const auto& b = config.disturbance_bound;
  spec_.adversary.disturbance = BoxSpec{{"tau_x", "tau_y", "tau_z"}, {-b[0], -b[1], -b[2]}, {b[0], b[1], b[2]}};
  spec_.adversary.observation_dim = 17;
}

void Quadrotor::rhs(double, const double* y, double* ydot) { quadrotor_rhs(config_.params, y, thrust_, torque_.data(), ydot); }

void Quadrotor::observe(std::span<float> o) const {
  for (int i = 0; i < 3; ++i) o[i] = static_cast<float>(state_[kPos + i]);
  for (int i = 0; i < 4; ++i) o[3 + i] = static_cast<float>(state_[kQuat + i]);
  for (int i = 0; i < 3; ++i) o[7 + i] = static_cast<float>(state_[kVel + i]);
  for (int i = 0; i < 3; ++i) o[10 + i] = static_cast<float>(state_[kRate + i]);
  for (int i = 0; i < 4; ++i) o[13 + i] = last_action_[i];
}

void Quadrotor::update_adversary_state() {
  const auto e = euler_from_quaternion(state_.data() + kQuat);
  adversary_state_ = {e[0], e[1], e[2], state_[kRate], state_[kRate + 1], state_[kRate + 2]};
}

bool Quadrotor::crashed(std::span<const double> s) const {
  const auto e = euler_from_quaternion(s.data() + kQuat);
  if (std::fabs(e[0]) > config_.max_tilt || std::fabs(e[1]) > config_.max_tilt) return true;
  for (int i = 0; i < 3; ++i)
    if (std::fabs(s[kRate + i]) > config_.max_rate) return true;
  return s[kPos + 2] < config_.min_altitude;
}

void Quadrotor::reset(RandomStream& rng, std::span<float> observation) {
  detail::check_size(kName, "observation", observation, 17);
  const auto& c = config_;
  for (int i = 0; i < 3; ++i) state_[kPos + i] = c.goal[i] + rng.uniform(-c.init_position, c.init_position);
  const double phi = rng.uniform(-c.init_tilt, c.init_tilt);
  const double theta = rng.uniform(-c.init_tilt, c.init_tilt);
  const double psi = rng.uniform(-c.init_yaw, c.init_yaw);
  const auto q = quaternion_from_euler(phi, theta, psi);
  for (int i = 0; i < 4; ++i) state_[kQuat + i] = q[i];
  for (int i = 0; i < 3; ++i) state_[kVel + i] = rng.uniform(-c.init_velocity, c.init_velocity);
  state_[kRate + 0] = rng.uniform(-c.init_tilt_rate, c.init_tilt_rate);
  state_[kRate + 1] = rng.uniform(-c.init_tilt_rate, c.init_tilt_rate);
  state_[kRate + 2] = rng.uniform(-c.init_yaw_rate, c.init_yaw_rate);
  last_action_ = {};
  applied_disturbance_ = {};
  in_step_ = false;
  steps_ = 0;
  time_ = 0.0;
  done_ = false;
  update_adversary_state();
  observe(observation);
  observe(observation_);
  if (disturbance_) disturbance_->reset(rng);
}

void Quadrotor::set_state(std::span<const double> state, std::span<float> observation) {
  detail::check_finite_state(kName, state, kQuadrotorStateDim);
  detail::check_size(kName, "observation", observation, 17);
  const double n = std::sqrt(state[kQuat] * state[kQuat] + state[kQuat + 1] * state[kQuat + 1] +
                             state[kQuat + 2] * state[kQuat + 2] + state[kQuat + 3] * state[kQuat + 3]);
  if (!(n > 0.5 && n < 2.0))
    throw std::invalid_argument("quadrotor: the quaternion of the state has norm " + std::to_string(n) + ", expected 1");
  for (int i = 0; i < kQuadrotorStateDim; ++i) state_[i] = state[i];
  normalize_quaternion(state_.data() + kQuat);
  update_adversary_state();
  observe(observation);
  observe(observation_);
}

StepResult Quadrotor::step(std::span<const float> action, std::span<float> observation) {
  detail::check_size(kName, "observation", observation, 17);
  begin_step(action);
  while (physics_step_pending()) physics_step();
  return end_step(observation);
}

void Quadrotor::begin_step(std::span<const float> action) {
  detail::check_running(kName, done_);
  if (in_step_) throw std::logic_error("quadrotor: begin_step() while a step is in progress");
  detail::check_size(kName, "action", action, 4);
  for (int i = 0; i < 4; ++i)
    last_action_[i] = std::isfinite(action[i]) ? std::clamp(action[i], -1.0f, 1.0f) : -1.0f;
  double forces[4];
  motor_forces(config_.params, last_action_.data(), forces);
  motor_torques(config_.params, forces, motor_torque_.data());
  thrust_ = forces[0] + forces[1] + forces[2] + forces[3];
  substep_ = 0;
  step_crashed_ = false;
  in_step_ = true;
}

bool Quadrotor::physics_step_pending() const {
  return in_step_ && !step_crashed_ && substep_ < config_.control_substeps;
}

DisturbanceQuery Quadrotor::pending_disturbance_query() const { return {adversary_state_, observation_, steps_, time_}; }

void Quadrotor::physics_step() {
  if (!physics_step_pending()) throw std::logic_error("quadrotor: physics_step() without a pending physics step");
  const auto& c = config_;
  if (disturbance_) {
    disturbance_->disturbance(pending_disturbance_query(), command_);
  } else {
    command_ = {};
  }
  for (int i = 0; i < 3; ++i)
    applied_disturbance_[i] = detail::clip(command_[i], -c.disturbance_bound[i], c.disturbance_bound[i]);
  if (!c.yaw_disturbance) applied_disturbance_[2] = 0.0;
  for (int i = 0; i < 3; ++i) torque_[i] = motor_torque_[i] + applied_disturbance_[i];
  integrator_->advance(time_, c.physics_dt, state_);
  time_ += c.physics_dt;
  normalize_quaternion(state_.data() + kQuat);
  update_adversary_state();
  step_crashed_ = crashed(state_);
  ++substep_;
}

StepResult Quadrotor::end_step(std::span<float> observation) {
  detail::check_size(kName, "observation", observation, 17);
  if (!in_step_ || physics_step_pending())
    throw std::logic_error("quadrotor: end_step() before the step's physics steps are done");
  in_step_ = false;
  const auto& c = config_;
  ++steps_;

  StepResult r;
  double dist2 = 0.0, action2 = 0.0, rate2 = 0.0;
  for (int i = 0; i < 3; ++i) dist2 += (state_[kPos + i] - c.goal[i]) * (state_[kPos + i] - c.goal[i]);
  for (int i = 0; i < 4; ++i) action2 += double(last_action_[i]) * last_action_[i];
  for (int i = 0; i < 3; ++i) rate2 += state_[kRate + i] * state_[kRate + i];
  r.reward = -std::sqrt(dist2) - 1e-4 * std::sqrt(action2) - 1e-3 * std::sqrt(rate2);
  if (step_crashed_) {
    r.reward -= c.crash_penalty;
    r.terminated = true;
    r.info.outcome = Outcome::crashed;
  } else if (steps_ >= c.max_steps) {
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
