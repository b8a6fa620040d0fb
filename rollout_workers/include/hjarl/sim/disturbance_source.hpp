#pragma once
// The adversary of an environment, whatever it is: nothing, the worst case of an HJ value function, random
// or constant disturbances, a scripted or HJ attacker in the game, or (later) a learned policy network.
//
// Call order, per environment (each environment owns its source exclusively; sources keep per-episode
// state and query buffers):
//   bind(spec)                once, when the environment adopts the source: checks dimensions and bounds
//                             and allocates every buffer (throws std::invalid_argument naming the mismatch);
//   reset(rng)                at every episode start, after the environment drew its initial state: the
//                             source draws its episode level and the seed of its in-episode stream here;
//   disturbance(query, d)     at every physics step: writes spec.disturbance.dim() numbers into d. Must not
//                             allocate. The environment clips d to the spec's bound afterwards, so no source
//                             can exceed the physically feasible set.
//
// A learned adversary (RARL/RAP, network from hjarl_nn) implements the same three calls: bind() checks that
// its network reads spec.observation_dim (or spec.state.dim()) numbers and writes spec.disturbance.dim();
// disturbance() runs the network on query.observation (or query.state) and scales its [-1, 1] output by
// spec.disturbance.high.
#include <cmath>
#include <span>
#include <string>

#include "hjarl/sim/random.hpp"
#include "hjarl/sim/spec.hpp"

namespace hjarl::sim {

struct DisturbanceQuery {
  std::span<const double> state;        // spec.state.dim(): the adversary's state (HJ model coordinates)
  std::span<const float> observation;   // spec.observation_dim: what the policy sees
  int step = 0;                         // control step in the episode
  double time = 0.0;                    // seconds since the episode start (physics time)
};

class DisturbanceSource {
 public:
  virtual ~DisturbanceSource() = default;
  virtual const std::string& name() const = 0;
  virtual void bind(const DisturbanceSpec& spec) = 0;
  virtual void reset(RandomStream& rng) = 0;
  virtual void disturbance(const DisturbanceQuery& query, std::span<double> d) = 0;
  // The episode's disturbance level (HJ sources), or NaN for sources without levels.
  virtual double level() const { return NAN; }
};

}  // namespace hjarl::sim
