#pragma once
// The one-vs-one reach-avoid game with single integrators (REFERENCE.md 1), from the defender's side: the
// policy drives the defender, the adversary (disturbance source) drives the attacker.
//
//   state = observation = (xA, yA, xD, yD) on the map [-1, 1]^2 (positions are clamped onto the map)
//   action a in [-1, 1]^2: defender velocity vD * a, with |a| <= 1 (disk, the HJ model's set, default) or
//          a clipped per axis (box, the authors' version, which lets the defender run vD sqrt(2) on diagonals)
//   disturbance: attacker velocity, |vA_vec| <= vA (clipped onto the disk)
//   dynamics: p += v dt with v constant over the step, which is exact (no integrator needed)
//   reward: -|pA - pD| after the move; +capture_reward on capture; -arrival_penalty on arrival
//   terminal: arrival (attacker in a destination) is checked before capture (|pA - pD| <= capture radius)
//   truncated after max_steps (2000 at 200 Hz: 10 s)
//   initial state: attacker uniform on [-0.99, 0.99]^2 outside the destinations, defender uniform on the same
//   square at least the capture radius away from the attacker (rejection sampling).
#include <array>
#include <vector>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/systems/shapes.hpp"
#include "hjarl/sim/environment.hpp"

namespace hjarl::sim {

struct ReachAvoidSigConfig {
  double attacker_speed = 1.0;
  double defender_speed = 1.5;
  double capture_radius = 0.1;
  std::vector<hj::Rectangle> destinations{{0.6, 0.8, 0.1, 0.3}};
  bool defender_box = false;      // config "defender_action: disk | box"
  double dt = 0.005;              // 200 Hz
  int max_steps = 2000;
  double map_half_width = 1.0;
  double spawn_half_width = 0.99;
  double capture_reward = 200.0;
  double arrival_penalty = 200.0;
};

// Reads the keys above from a map (all optional); throws config::ConfigError naming a bad key.
ReachAvoidSigConfig read_reach_avoid_sig_config(const config::Node& node);
// Destination rectangles from [[x_min, x_max, y_min, y_max], ...] (shared with the Dubins game).
std::vector<hj::Rectangle> read_destinations(const config::Node& node, std::string_view key,
                                             std::vector<hj::Rectangle> default_value);
bool in_destination(const std::vector<hj::Rectangle>& destinations, double x, double y);

class ReachAvoidSig final : public Environment {
 public:
  explicit ReachAvoidSig(const ReachAvoidSigConfig& config = {});
  const EnvSpec& spec() const override { return spec_; }
  const ReachAvoidSigConfig& config() const { return config_; }
  void reset(RandomStream& rng, std::span<float> observation) override;
  StepResult step(std::span<const float> action, std::span<float> observation) override;
  std::span<const double> state() const override { return state_; }
  void set_state(std::span<const double> state, std::span<float> observation) override;
  // The attacker velocity applied in the last step (after clipping onto the disk).
  std::array<double, 2> last_attacker_velocity() const { return attacker_velocity_; }

 private:
  void observe(std::span<float> observation) const;

  ReachAvoidSigConfig config_;
  EnvSpec spec_;
  std::array<double, 4> state_{};
  std::array<double, 2> attacker_velocity_{};
  std::array<double, 2> command_{};  // the source's raw output
  std::array<float, 4> observation_{};  // what the adversary reads
};

}  // namespace hjarl::sim
