#include "hjarl/sim/reach_avoid_sig.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "env_checks.hpp"

namespace hjarl::sim {

namespace {
constexpr const char* kName = "reach_avoid_sig";

BoxSpec box(std::vector<std::string> names, double lo, double hi) {
  BoxSpec b;
  b.low.assign(names.size(), lo);
  b.high.assign(names.size(), hi);
  b.names = std::move(names);
  return b;
}
}  // namespace

std::vector<hj::Rectangle> read_destinations(const config::Node& node, std::string_view key,
                                             std::vector<hj::Rectangle> default_value) {
  if (!node.has(key)) return default_value;
  std::vector<hj::Rectangle> out;
  for (const auto& item : node.at(key).items()) {
    const auto v = item.as<std::vector<double>>();
    if (v.size() != 4 || !(v[0] < v[1]) || !(v[2] < v[3]))
      item.fail("expected [x_min, x_max, y_min, y_max] with x_min < x_max and y_min < y_max");
    out.push_back({v[0], v[1], v[2], v[3]});
  }
  if (out.empty()) node.at(key).fail("expected at least one destination rectangle");
  return out;
}

bool in_destination(const std::vector<hj::Rectangle>& destinations, double x, double y) {
  for (const auto& r : destinations)
    if (x >= r.x_min && x <= r.x_max && y >= r.y_min && y <= r.y_max) return true;
  return false;
}

ReachAvoidSigConfig read_reach_avoid_sig_config(const config::Node& node) {
  ReachAvoidSigConfig c;
  c.attacker_speed = node.get_positive("attacker_speed", c.attacker_speed);
  c.defender_speed = node.get_positive("defender_speed", c.defender_speed);
  c.capture_radius = node.get_positive("capture_radius", c.capture_radius);
  c.destinations = read_destinations(node, "destinations", c.destinations);
  const std::string action_set = node.get_enum("defender_action", {"disk", "box", "circle"}, "disk");
  c.defender_box = action_set == "box";
  c.defender_circle = action_set == "circle";
  c.dt = node.get_positive("dt", c.dt);
  c.max_steps = node.get_in_range("max_steps", 1, 100000000, c.max_steps);
  c.map_half_width = node.get_positive("map_half_width", c.map_half_width);
  c.spawn_half_width = node.get_positive("spawn_half_width", c.spawn_half_width);
  if (c.spawn_half_width > c.map_half_width) node.at("spawn_half_width").fail("must not exceed map_half_width");
  c.capture_reward = node.get<double>("capture_reward", c.capture_reward);
  c.arrival_penalty = node.get<double>("arrival_penalty", c.arrival_penalty);
  c.distance_reward_weight = node.get_in_range("distance_reward_weight", 0.0, 1e6, c.distance_reward_weight);
  c.distance_potential = node.get_enum("distance_reward", {"penalty", "potential"}, "penalty") == "potential";
  c.shaping_gamma = node.get_in_range("shaping_gamma", 0.0, 1.0, c.shaping_gamma);
  c.relative_observation = node.get_enum("observation", {"positions", "relative"}, "positions") == "relative";
  if (const auto b = node.optional_child("boundary_starts")) {
    auto& s = c.boundary_starts;
    s.fraction = b->get_in_range("fraction", 0.0, 1.0, s.fraction);
    s.band = b->get_positive("band", s.band);
    s.defender_side = b->get_enum("side", {"both", "defender"}, "both") == "defender";
    s.value_function = b->get<std::string>("value_function", s.value_function);
    if (s.value_function.empty()) b->at("value_function").fail("must not be empty");
    s.max_draws = b->get_in_range("max_draws", 1, 100000000, s.max_draws);
    b->finish();
  }
  return c;
}

int sig_observation_dim(const ReachAvoidSigConfig& config) {
  return config.relative_observation ? 7 + 6 * static_cast<int>(config.destinations.size()) : 4;
}

void sig_observation(const ReachAvoidSigConfig& config, std::span<const double> state, std::span<float> observation) {
  detail::check_size(kName, "state", state, 4);
  detail::check_size(kName, "observation", observation, sig_observation_dim(config));
  const double xA = state[0], yA = state[1], xD = state[2], yD = state[3];
  for (std::size_t i = 0; i < 4; ++i) observation[i] = static_cast<float>(state[i]);
  if (!config.relative_observation) return;
  std::size_t k = 4;
  const auto relative = [&](double x, double y, double cx, double cy) {
    observation[k++] = static_cast<float>(x - cx);
    observation[k++] = static_cast<float>(y - cy);
    observation[k++] = static_cast<float>(std::sqrt((x - cx) * (x - cx) + (y - cy) * (y - cy)));
  };
  relative(xA, yA, xD, yD);
  for (const auto& r : config.destinations) {
    const double cx = 0.5 * (r.x_min + r.x_max), cy = 0.5 * (r.y_min + r.y_max);
    relative(xA, yA, cx, cy);
    relative(xD, yD, cx, cy);
  }
}

ReachAvoidSig::ReachAvoidSig(const ReachAvoidSigConfig& config) : config_(config) {
  if (config.defender_box && config.defender_circle)
    throw std::invalid_argument(std::string(kName) + ": defender_box and defender_circle exclude each other");
  if (!(config.attacker_speed > 0 && config.defender_speed > 0 && config.capture_radius > 0 && config.dt > 0 &&
        config.max_steps > 0 && config.map_half_width > 0 && config.spawn_half_width > 0 &&
        config.spawn_half_width <= config.map_half_width && !config.destinations.empty()))
    throw std::invalid_argument(std::string(kName) + ": speeds, capture_radius, dt, max_steps and half-widths must be "
                                "positive, spawn_half_width <= map_half_width, and at least one destination given");
  const auto& b = config.boundary_starts;
  if (!(config.distance_reward_weight >= 0) || !(config.shaping_gamma >= 0 && config.shaping_gamma <= 1) ||
      !(b.fraction >= 0 && b.fraction <= 1) || !(b.band > 0) || b.max_draws < 1)
    throw std::invalid_argument(std::string(kName) + ": distance_reward_weight must be >= 0, shaping_gamma in [0, 1], "
                                "boundary_starts.fraction in [0, 1], boundary_starts.band > 0 and "
                                "boundary_starts.max_draws >= 1");
  const double m = config.map_half_width;
  spec_.name = kName;
  const BoxSpec positions = box({"xA", "yA", "xD", "yD"}, -m, m);
  spec_.observation = positions;
  if (config.relative_observation) {
    // Bounds of the differences of two points on the map (or of a point and a centre c), and of their norms.
    auto& o = spec_.observation;
    const auto add = [&o](std::string name, double lo, double hi) {
      o.names.push_back(std::move(name));
      o.low.push_back(lo);
      o.high.push_back(hi);
    };
    const auto relative = [&add, m](const std::string& suffix, double cx, double cy) {
      add("dx_" + suffix, -m - cx, m - cx);
      add("dy_" + suffix, -m - cy, m - cy);
      add("d_" + suffix, 0.0, std::hypot(m + std::fabs(cx), m + std::fabs(cy)));
    };
    add("dx_AD", -2 * m, 2 * m);
    add("dy_AD", -2 * m, 2 * m);
    add("d_AD", 0.0, 2 * std::sqrt(2.0) * m);
    for (std::size_t k = 0; k < config.destinations.size(); ++k) {
      const auto& r = config.destinations[k];
      const double cx = 0.5 * (r.x_min + r.x_max), cy = 0.5 * (r.y_min + r.y_max);
      relative("A" + std::to_string(k), cx, cy);
      relative("D" + std::to_string(k), cx, cy);
    }
  }
  spec_.action = box({"vx_D", "vy_D"}, -1.0, 1.0);
  spec_.max_steps = config.max_steps;
  spec_.control_dt = config.dt;
  spec_.adversary.task = kName;
  spec_.adversary.state = positions;
  spec_.adversary.disturbance = box({"vx_A", "vy_A"}, -config.attacker_speed, config.attacker_speed);
  spec_.adversary.disturbance_in_ball = true;
  spec_.adversary.observation_dim = 4;
}

void ReachAvoidSig::observe(std::span<float> observation) const {
  sig_observation(config_, state_, observation);
}

void ReachAvoidSig::observe_state() {
  for (std::size_t i = 0; i < 4; ++i) observation_[i] = static_cast<float>(state_[i]);
}

void ReachAvoidSig::set_start_value_function(hj::ValueFunctionSource* vf) {
  if (vf && vf->state_dim() != 4)
    throw std::invalid_argument(std::string(kName) + ": boundary_starts value function \"" + vf->info().name + "\" has " +
                                std::to_string(vf->state_dim()) + " dimensions, expected 4 (xA, yA, xD, yD)");
  start_vf_ = vf;
  candidates_.reserve(4 * kBoundaryBatch);
}

void ReachAvoidSig::draw_uniform_start(RandomStream& rng, double* x) const {
  const double s = config_.spawn_half_width;
  // Rejection sampling; the accepted region is most of the square, so a handful of draws at most.
  do {
    x[0] = rng.uniform(-s, s);
    x[1] = rng.uniform(-s, s);
  } while (in_destination(config_.destinations, x[0], x[1]));
  do {
    x[2] = rng.uniform(-s, s);
    x[3] = rng.uniform(-s, s);
  } while (std::hypot(x[0] - x[2], x[1] - x[3]) < config_.capture_radius);
}

void ReachAvoidSig::draw_boundary_start(RandomStream& rng) {
  const auto& b = config_.boundary_starts;
  ++boundary_starts_;
  for (int drawn = 0; drawn < b.max_draws;) {
    const int n = std::min(kBoundaryBatch, b.max_draws - drawn);
    candidates_.resize(static_cast<std::size_t>(4 * n));
    for (int k = 0; k < n; ++k) draw_uniform_start(rng, candidates_.data() + 4 * k);
    drawn += n;
    start_vf_->query(candidates_, {}, start_values_);
    for (int k = 0; k < n; ++k) {
      const double v = start_values_.values[static_cast<std::size_t>(k)];
      if (v < b.band && (b.defender_side ? v >= 0.0 : v > -b.band)) {
        std::copy_n(candidates_.begin() + 4 * k, 4, state_.begin());
        return;
      }
    }
  }
  std::copy_n(candidates_.end() - 4, 4, state_.begin());  // no hit in max_draws: the last candidate, counted
  ++boundary_start_misses_;
}

void ReachAvoidSig::reset(RandomStream& rng, std::span<float> observation) {
  detail::check_size(kName, "observation", observation, spec_.observation.dim());
  // The uniform start consumes the stream exactly as without the curriculum when fraction is 0.
  if (config_.boundary_starts.enabled()) {
    if (!start_vf_)
      throw std::logic_error(std::string(kName) + ": boundary_starts.fraction > 0 but no value function was given "
                             "(set_start_value_function, or make_environment with a ValueFunctionCache)");
    if (rng.uniform() < config_.boundary_starts.fraction)
      draw_boundary_start(rng);
    else
      draw_uniform_start(rng, state_.data());
  } else {
    draw_uniform_start(rng, state_.data());
  }
  steps_ = 0;
  done_ = false;
  attacker_velocity_ = {0.0, 0.0};
  observe(observation);
  observe_state();
  if (disturbance_) disturbance_->reset(rng);
}

void ReachAvoidSig::set_state(std::span<const double> state, std::span<float> observation) {
  detail::check_finite_state(kName, state, 4);
  detail::check_size(kName, "observation", observation, spec_.observation.dim());
  for (int i = 0; i < 4; ++i) state_[i] = state[i];
  observe(observation);
  observe_state();
}

StepResult ReachAvoidSig::step(std::span<const float> action, std::span<float> observation) {
  detail::check_running(kName, done_);
  detail::check_size(kName, "action", action, 2);
  detail::check_size(kName, "observation", observation, spec_.observation.dim());
  double ax = action[0], ay = action[1];
  if (config_.defender_box) {
    ax = detail::clip(ax, -1.0, 1.0);
    ay = detail::clip(ay, -1.0, 1.0);
  } else if (config_.defender_circle) {
    const double n = std::hypot(ax, ay);
    if (n > 0) {
      ax /= n;
      ay /= n;
    }
  } else {
    detail::clip_to_disk(ax, ay, 1.0);
  }
  if (disturbance_) {
    DisturbanceQuery q{state_, observation_, steps_, steps_ * config_.dt};
    disturbance_->disturbance(q, command_);
  } else {
    command_ = {0.0, 0.0};
  }
  double vx = command_[0], vy = command_[1];
  detail::clip_to_disk(vx, vy, config_.attacker_speed);
  attacker_velocity_ = {vx, vy};
  const double distance_before = std::hypot(state_[0] - state_[2], state_[1] - state_[3]);
  const double m = config_.map_half_width, dt = config_.dt;
  state_[0] = std::clamp(state_[0] + vx * dt, -m, m);
  state_[1] = std::clamp(state_[1] + vy * dt, -m, m);
  state_[2] = std::clamp(state_[2] + config_.defender_speed * ax * dt, -m, m);
  state_[3] = std::clamp(state_[3] + config_.defender_speed * ay * dt, -m, m);
  ++steps_;

  StepResult r;
  const double distance = std::hypot(state_[0] - state_[2], state_[1] - state_[3]);
  const double w = config_.distance_reward_weight;
  r.reward = config_.distance_potential ? w * (distance_before - config_.shaping_gamma * distance) : -w * distance;
  const bool arrived = in_destination(config_.destinations, state_[0], state_[1]);
  if (config_.distance_potential && (arrived || distance <= config_.capture_radius))
    r.reward += w * config_.shaping_gamma * distance;  // Phi(terminal) = 0: the episode's shaping sums to w d_0
  if (arrived) {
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
  observe_state();
  return r;
}

}  // namespace hjarl::sim
