#pragma once
// Gymnasium's Pendulum-v1, exactly (gymnasium/envs/classic_control/pendulum.py), the learner's sanity task:
//
//   u = clip(a, -2, 2)
//   reward = -(angle_normalize(th)^2 + 0.1 thdot^2 + 0.001 u^2)      (of the state before the step)
//   thdot' = clip(thdot + (3 g / (2 l) sin th + 3 / (m l^2) (u + d)) dt, -8, 8)
//   th'    = th + thdot' dt                                          (th itself is not wrapped)
//   observation = (cos th, sin th, thdot) as float32; g = 10, m = 1, l = 1, dt = 0.05
//   reset: th ~ U(-pi, pi), thdot ~ U(-1, 1); truncated after 200 steps (TimeLimit), never terminated.
//
// d is the adversary's torque (0 without a source, which is Gymnasium's pendulum; its bound is a config
// value, default the max torque 2); it acts on the dynamics only, the reward charges the policy's u.
// Arithmetic is in double, as Gymnasium's numpy float64 state (u is the float32 action widened).
#include <array>

#include "hjarl/common/config.hpp"
#include "hjarl/sim/environment.hpp"

namespace hjarl::sim {

struct PendulumConfig {
  double g = 10.0;
  double m = 1.0;
  double l = 1.0;
  double dt = 0.05;
  double max_speed = 8.0;
  double max_torque = 2.0;
  int max_steps = 200;
  double disturbance_bound = 2.0;
};

PendulumConfig read_pendulum_config(const config::Node& node);

class Pendulum final : public Environment {
 public:
  explicit Pendulum(const PendulumConfig& config = {});
  const EnvSpec& spec() const override { return spec_; }
  void reset(RandomStream& rng, std::span<float> observation) override;
  StepResult step(std::span<const float> action, std::span<float> observation) override;
  std::span<const double> state() const override { return state_; }  // (th, thdot)
  void set_state(std::span<const double> state, std::span<float> observation) override;

 private:
  void observe(std::span<float> observation) const;

  PendulumConfig config_;
  EnvSpec spec_;
  std::array<double, 2> state_{};
  std::array<double, 2> adversary_state_{};  // (th wrapped to [-pi, pi), thdot)
  std::array<double, 1> command_{};
  std::array<float, 3> observation_{};
};

}  // namespace hjarl::sim
