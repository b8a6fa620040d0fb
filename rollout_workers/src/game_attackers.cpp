#include "hjarl/sim/game_attackers.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hjarl::sim {

namespace {
void require_task(const std::string& source, const DisturbanceSpec& spec, const char* task) {
  if (spec.task != task)
    throw std::invalid_argument(source + ": drives the attacker of " + task + ", not of " + spec.task);
}

void require_dim(const std::string& source, const hj::ValueFunctionSource& vf, int dim, const char* what) {
  if (vf.state_dim() != dim)
    throw std::invalid_argument(source + ": value function " + vf.info().name + " has " + std::to_string(vf.state_dim()) +
                                " dimensions, the " + what + " value function needs " + std::to_string(dim));
}

double wrap(double a) {
  constexpr double kPi = 3.14159265358979323846;
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}
}  // namespace


std::array<double, 2> direction_to_destination(const std::vector<hj::Rectangle>& destinations, double x, double y) {
  double best = INFINITY, dx = 0.0, dy = 0.0;
  for (const auto& r : destinations) {
    const double px = std::clamp(x, r.x_min, r.x_max), py = std::clamp(y, r.y_min, r.y_max);
    const double d = std::hypot(px - x, py - y);
    if (d < best) {
      best = d;
      dx = px - x;
      dy = py - y;
    }
  }
  if (!(best > 0)) return {0.0, 0.0};
  return {dx / best, dy / best};
}

SigHjAttacker::SigHjAttacker(hj::ValueFunctionSource& vf_1v1, hj::ValueFunctionSource& vf_1v0,
                             std::vector<hj::Rectangle> destinations, double flat_gradient)
    : vf_1v1_(vf_1v1), vf_1v0_(vf_1v0), destinations_(std::move(destinations)), flat_gradient_(flat_gradient) {
  if (!(flat_gradient >= 0)) throw std::invalid_argument(name_ + ": flat_gradient must be >= 0");
  require_dim(name_, vf_1v1, 4, "1v1");
  require_dim(name_, vf_1v0, 2, "1v0");
  if (destinations_.empty()) throw std::invalid_argument(name_ + ": no destinations");
}

void SigHjAttacker::bind(const DisturbanceSpec& spec) {
  require_task(name_, spec, "reach_avoid_sig");
  speed_ = spec.disturbance.high[0];
  r1v1_.values.reserve(1);
  r1v1_.gradients.reserve(4);
  r1v1_.in_bounds.reserve(1);
  r1v0_.values.reserve(1);
  r1v0_.gradients.reserve(2);
  r1v0_.in_bounds.reserve(1);
  counts_ = {};
}

void SigHjAttacker::disturbance(const DisturbanceQuery& query, std::span<double> d) {
  for (int i = 0; i < 4; ++i) x4_[i] = query.state[i];
  vf_1v1_.query(x4_, options_, r1v1_);
  const double gx = r1v1_.gradients[0], gy = r1v1_.gradients[1];
  const double n = std::hypot(gx, gy);
  if (r1v1_.values[0] < 0.0f && n > flat_gradient_) {
    d[0] = -speed_ * gx / n;
    d[1] = -speed_ * gy / n;
    ++counts_[kOneVsOne];
    return;
  }
  x2_ = {x4_[0], x4_[1]};
  vf_1v0_.query(x2_, options_, r1v0_);
  const double hx = r1v0_.gradients[0], hy = r1v0_.gradients[1];
  const double m = std::hypot(hx, hy);
  if (m > flat_gradient_) {
    d[0] = -speed_ * hx / m;
    d[1] = -speed_ * hy / m;
    ++counts_[kOneVsZero];
    return;
  }
  const auto dir = direction_to_destination(destinations_, x4_[0], x4_[1]);
  d[0] = speed_ * dir[0];
  d[1] = speed_ * dir[1];
  ++counts_[kStraight];
}

namespace {
// Turn rate towards the nearest destination point: gain x heading error, saturated (0 inside a destination).
double turn_towards(const std::vector<hj::Rectangle>& destinations, const double* s, double gain, double bound) {
  const auto dir = direction_to_destination(destinations, s[0], s[1]);
  if (dir[0] == 0.0 && dir[1] == 0.0) return 0.0;
  const double error = wrap(std::atan2(dir[1], dir[0]) - s[2]);
  return std::clamp(gain * error, -bound, bound);
}
}  // namespace

DubinsHjAttacker::DubinsHjAttacker(hj::ValueFunctionSource& vf_1v0, std::vector<hj::Rectangle> destinations,
                                   double flat_gradient, double turn_gain)
    : vf_(vf_1v0), destinations_(std::move(destinations)), flat_gradient_(flat_gradient), turn_gain_(turn_gain) {
  require_dim(name_, vf_1v0, 3, "dubins 1v0");
  if (destinations_.empty()) throw std::invalid_argument(name_ + ": no destinations");
  if (!(flat_gradient >= 0) || !(turn_gain > 0))
    throw std::invalid_argument(name_ + ": flat_gradient must be >= 0 and turn_gain > 0");
}

void DubinsHjAttacker::bind(const DisturbanceSpec& spec) {
  require_task(name_, spec, "reach_avoid_dubins");
  max_turn_ = spec.disturbance.high[0];
  result_.values.reserve(1);
  result_.gradients.reserve(3);
  result_.in_bounds.reserve(1);
}

void DubinsHjAttacker::disturbance(const DisturbanceQuery& query, std::span<double> d) {
  x3_ = {query.state[0], query.state[1], query.state[2]};
  vf_.query(x3_, options_, result_);
  const double p = result_.gradients[2];
  if (std::fabs(p) >= flat_gradient_) {
    d[0] = p > 0.0 ? -max_turn_ : max_turn_;
    return;
  }
  d[0] = turn_towards(destinations_, x3_.data(), turn_gain_, max_turn_);
  ++flat_steps_;
}

ScriptedAttacker::ScriptedAttacker(std::vector<hj::Rectangle> destinations, double turn_gain)
    : destinations_(std::move(destinations)), turn_gain_(turn_gain) {
  if (destinations_.empty()) throw std::invalid_argument(name_ + ": no destinations");
  if (!(turn_gain > 0)) throw std::invalid_argument(name_ + ": turn_gain must be > 0");
}

void ScriptedAttacker::bind(const DisturbanceSpec& spec) {
  if (spec.task == "reach_avoid_sig")
    dubins_ = false;
  else if (spec.task == "reach_avoid_dubins")
    dubins_ = true;
  else
    throw std::invalid_argument(name_ + ": drives the attacker of reach_avoid_sig or reach_avoid_dubins, not of " + spec.task);
  bound_ = spec.disturbance.high[0];
}

void ScriptedAttacker::disturbance(const DisturbanceQuery& query, std::span<double> d) {
  if (!dubins_) {
    const auto dir = direction_to_destination(destinations_, query.state[0], query.state[1]);
    d[0] = bound_ * dir[0];
    d[1] = bound_ * dir[1];
    return;
  }
  d[0] = turn_towards(destinations_, query.state.data(), turn_gain_, bound_);
}

}  // namespace hjarl::sim
