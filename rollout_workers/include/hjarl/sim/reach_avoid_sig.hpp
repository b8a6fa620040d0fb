#pragma once
// The one-vs-one reach-avoid game with single integrators (REFERENCE.md 1), from the defender's side: the
// policy drives the defender, the adversary (disturbance source) drives the attacker.
//
//   state = (xA, yA, xD, yD) on the map [-1, 1]^2 (positions are clamped onto the map)
//   observation (of the policy): observation: positions (default, the authors'): the state. observation: relative:
//          the state followed by the geometry the optimal defender is a function of (Apollonius circles of the two
//          positions, distances to the destination), which a small tanh network otherwise has to build itself:
//            xA - xD, yA - yD, |pA - pD|, then per destination k (centre c_k of its rectangle)
//            xA - cx_k, yA - cy_k, |pA - c_k|, xD - cx_k, yD - cy_k, |pD - c_k|
//          (7 + 6 x destinations entries; sig_observation()). The adversary always observes the state.
//   action a in [-1, 1]^2: defender velocity vD * a, with |a| <= 1 (disk, the HJ model's set, default) or
//          a clipped per axis (box, the authors' version, which lets the defender run vD sqrt(2) on diagonals), or
//          vD * a / |a| (circle: always full speed, the disk's boundary, where every optimal HJ defender input lies;
//          a = 0 stands still). With circle only the direction of the policy's mean matters, so a Gaussian policy
//          cannot lose its angular resolution by growing its mean far outside the disk.
//   disturbance: attacker velocity, |vA_vec| <= vA (clipped onto the disk)
//   dynamics: p += v dt with v constant over the step, which is exact (no integrator needed)
//   reward: distance term + capture_reward on capture - arrival_penalty on arrival, with distance term (w =
//           distance_reward_weight, d = |pA - pD| before the step, d' after it)
//             distance_reward: penalty    -w d'  (w = 1: the authors' reward)
//             distance_reward: potential  w (d - gamma d'), d' := 0 on termination: potential-based shaping with
//                                         Phi = -w d (Ng, Harada and Russell 1999), which leaves the optimal policies
//                                         of the discounted capture/arrival game unchanged when gamma =
//                                         shaping_gamma is the learner's discount
//   terminal: arrival (attacker in a destination) is checked before capture (|pA - pD| <= capture radius)
//   truncated after max_steps (2000 at 200 Hz: 10 s)
//   initial state: attacker uniform on [-0.99, 0.99]^2 outside the destinations, defender uniform on the same
//   square at least the capture radius away from the attacker (rejection sampling).
//   HJ-informed curriculum (boundary_starts, off by default): with probability `fraction` a start is drawn from
//   that distribution conditioned on |V_1v1(start)| < band (side: both) or 0 <= V_1v1(start) < band (side: defender),
//   i.e. near the HJ boundary between the attacker's and the defender's winning sets, where a policy has the least
//   slack (rejection sampling in batches of kBoundaryBatch
//   candidates, one value-function query per batch; after max_draws candidates without a hit the last candidate is
//   taken and counted in boundary_start_misses()). The value function is handed in by set_start_value_function()
//   (make_environment does it from a ValueFunctionCache); reset() throws while it is missing.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/systems/shapes.hpp"
#include "hjarl/hj/value_function_source.hpp"
#include "hjarl/sim/environment.hpp"

namespace hjarl::sim {

// Config key `boundary_starts: {fraction, band, side, value_function, max_draws}` of the SIG env.
struct BoundaryStartsConfig {
  double fraction = 0.0;                   // probability that an episode starts near the HJ boundary; 0: off
  double band = 0.05;                      // near: |V_1v1(xA, yA, xD, yD)| < band
  bool defender_side = false;              // config "side: both | defender": 0 <= V < band (the defender wins)
  std::string value_function = "sig_1v1";  // the 4D 1v1 reach-avoid value the band is measured on
  int max_draws = 4096;                    // candidates per start before giving up (counted)
  bool enabled() const { return fraction > 0.0; }
};

struct ReachAvoidSigConfig {
  double attacker_speed = 1.0;
  double defender_speed = 1.5;
  double capture_radius = 0.1;
  std::vector<hj::Rectangle> destinations{{0.6, 0.8, 0.1, 0.3}};
  bool defender_box = false;      // config "defender_action: disk | box | circle"
  bool defender_circle = false;   // "circle": full speed along a / |a|
  double dt = 0.005;              // 200 Hz
  int max_steps = 2000;
  double map_half_width = 1.0;
  double spawn_half_width = 0.99;
  double capture_reward = 200.0;
  double arrival_penalty = 200.0;
  double distance_reward_weight = 1.0;  // w of the distance term (the authors': penalty with w = 1)
  bool distance_potential = false;      // config "distance_reward: penalty | potential"
  double shaping_gamma = 0.99;          // potential only: must be the learner's gamma
  BoundaryStartsConfig boundary_starts;
  bool relative_observation = false;    // config "observation: positions | relative"
};

// Reads the keys above from a map (all optional); throws config::ConfigError naming a bad key.
ReachAvoidSigConfig read_reach_avoid_sig_config(const config::Node& node);
// Destination rectangles from [[x_min, x_max, y_min, y_max], ...] (shared with the Dubins game).
std::vector<hj::Rectangle> read_destinations(const config::Node& node, std::string_view key,
                                             std::vector<hj::Rectangle> default_value);
bool in_destination(const std::vector<hj::Rectangle>& destinations, double x, double y);
// The policy's observation of `config`: 4 entries, or 7 + 6 x destinations with relative_observation (see above).
int sig_observation_dim(const ReachAvoidSigConfig& config);
// Writes the observation of state (xA, yA, xD, yD) into `observation` (sig_observation_dim(config) floats), computed
// in double and rounded to float, as the environment observes. Allocates nothing; throws std::invalid_argument on
// wrong sizes.
void sig_observation(const ReachAvoidSigConfig& config, std::span<const double> state, std::span<float> observation);

class ReachAvoidSig final : public Environment {
 public:
  explicit ReachAvoidSig(const ReachAvoidSigConfig& config = {});
  const EnvSpec& spec() const override { return spec_; }
  const ReachAvoidSigConfig& config() const { return config_; }
  void reset(RandomStream& rng, std::span<float> observation) override;
  StepResult step(std::span<const float> action, std::span<float> observation) override;
  std::span<const double> state() const override { return state_; }
  void set_state(std::span<const double> state, std::span<float> observation) override;
  // The 4D value function of config().boundary_starts (not owned; nullptr detaches). Required by reset() when
  // boundary starts are enabled; checked to have 4 dimensions.
  void set_start_value_function(hj::ValueFunctionSource* vf);
  // Starts drawn near the boundary, and those of them that took the fallback after max_draws candidates.
  std::int64_t boundary_starts() const { return boundary_starts_; }
  std::int64_t boundary_start_misses() const { return boundary_start_misses_; }
  static constexpr int kBoundaryBatch = 32;
  // The attacker velocity applied in the last step (after clipping onto the disk).
  std::array<double, 2> last_attacker_velocity() const { return attacker_velocity_; }

 private:
  void observe(std::span<float> observation) const;  // the policy's (sig_observation)
  void observe_state();                               // the adversary's: observation_ = the state
  void draw_uniform_start(RandomStream& rng, double* x) const;
  void draw_boundary_start(RandomStream& rng);

  ReachAvoidSigConfig config_;
  EnvSpec spec_;
  std::array<double, 4> state_{};
  std::array<double, 2> attacker_velocity_{};
  std::array<double, 2> command_{};  // the source's raw output
  std::array<float, 4> observation_{};  // what the adversary reads: the state (whatever the policy observes)
  hj::ValueFunctionSource* start_vf_ = nullptr;
  std::vector<double> candidates_;      // kBoundaryBatch x 4 (reserved once)
  hj::ValueQueryResult start_values_;
  std::int64_t boundary_starts_ = 0, boundary_start_misses_ = 0;
};

}  // namespace hjarl::sim
