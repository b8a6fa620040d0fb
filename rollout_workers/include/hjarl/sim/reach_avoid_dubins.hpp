#pragma once
// The reach-avoid game with Dubins cars, as on the TurtleBot3 Burgers (REFERENCE.md 2), from the defender's
// side: the policy turns the defender, the adversary turns the attacker.
//
//   state = observation = (xA, yA, thA, xD, yD, thD); xy clamped onto the arena [-1.1, 1.1]^2, headings
//   wrapped to [-pi, pi)
//   action a in [-1, 1]: defender turn rate a x defender_max_turn; disturbance: attacker turn rate in
//   [-attacker_max_turn, attacker_max_turn]; both drive at the constant speed v
//   dynamics: with the turn rate w constant over the step the motion is an exact circular arc,
//     x += v/w (sin(th + w dt) - sin th), y -= v/w (cos(th + w dt) - cos th), th += w dt
//   (a straight segment when w = 0): no integrator, no discretisation error, circles of radius v / w
//   20 Hz, truncated after 300 steps (15 s); capture radius 0.30 m on xy; reward, arrival-before-capture
//   and terminal rewards as in the SIG game
//   initial state: attacker uniform on [-1, 1]^2 outside the destinations, defender on the same square at
//   least the capture radius away, headings uniform on [-pi, pi).
#include <array>
#include <vector>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/systems/shapes.hpp"
#include "hjarl/sim/environment.hpp"

namespace hjarl::sim {

struct ReachAvoidDubinsConfig {
  double speed = 0.22;
  double attacker_max_turn = 1.0;
  double defender_max_turn = 1.0;
  double capture_radius = 0.30;
  std::vector<hj::Rectangle> destinations{{0.6, 0.8, 0.1, 0.3}};
  double dt = 0.05;  // 20 Hz
  int max_steps = 300;
  double arena_half_width = 1.1;
  double spawn_half_width = 1.0;
  double capture_reward = 200.0;
  double arrival_penalty = 200.0;
};

ReachAvoidDubinsConfig read_reach_avoid_dubins_config(const config::Node& node);

// One exact arc step of a Dubins car: (x, y, th) moves at speed v with turn rate w for dt; th is wrapped.
void dubins_arc(double& x, double& y, double& th, double v, double w, double dt);

class ReachAvoidDubins final : public Environment {
 public:
  explicit ReachAvoidDubins(const ReachAvoidDubinsConfig& config = {});
  const EnvSpec& spec() const override { return spec_; }
  const ReachAvoidDubinsConfig& config() const { return config_; }
  void reset(RandomStream& rng, std::span<float> observation) override;
  StepResult step(std::span<const float> action, std::span<float> observation) override;
  std::span<const double> state() const override { return state_; }
  void set_state(std::span<const double> state, std::span<float> observation) override;
  double last_attacker_turn() const { return attacker_turn_; }

 private:
  void observe(std::span<float> observation) const;

  ReachAvoidDubinsConfig config_;
  EnvSpec spec_;
  std::array<double, 6> state_{};
  std::array<double, 1> command_{};
  double attacker_turn_ = 0.0;
  std::array<float, 6> observation_{};
};

}  // namespace hjarl::sim
