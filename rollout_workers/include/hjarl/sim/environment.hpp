#pragma once
// One environment of a task: a const model, a preallocated state, and reset/step that write into the
// caller's buffers. After construction (and the first reset) step() allocates nothing.
//
// Call order: set_disturbance(source) (optional; without one the adversary does nothing), reset(rng, obs),
// then step(action, obs) until the result says terminated or truncated, then reset again. step() after the
// end of an episode, or before the first reset, throws std::logic_error.
//
// terminated: the episode ended inside the task (capture, arrival, crash): the value of the last state is
// the terminal reward alone. truncated: the time limit cut it off: learners bootstrap V(s_T) (REFERENCE.md 4).
#include <cstdint>
#include <span>
#include <string_view>

#include "hjarl/sim/disturbance_source.hpp"
#include "hjarl/sim/random.hpp"
#include "hjarl/sim/spec.hpp"

namespace hjarl::sim {

enum class Outcome : std::uint8_t {
  running,           // the episode goes on
  time_limit,        // truncated at spec().max_steps
  attacker_arrived,  // game: the attacker reached the destination (attacker wins)
  captured,          // game: the defender captured the attacker (defender wins)
  crashed,           // quadrotor: attitude, rate or altitude limit
};
std::string_view outcome_name(Outcome o);

struct StepInfo {
  Outcome outcome = Outcome::running;
  double disturbance_level = NAN;  // the disturbance source's level this episode (NaN: none)
};

struct StepResult {
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
  StepInfo info;
};

class Environment {
 public:
  virtual ~Environment() = default;
  virtual const EnvSpec& spec() const = 0;

  // Adopts `source` (not owned; must outlive its use here), binding it to spec().adversary. nullptr: no adversary.
  void set_disturbance(DisturbanceSource* source) {
    if (source) source->bind(spec().adversary);
    disturbance_ = source;
  }
  DisturbanceSource* disturbance() const { return disturbance_; }

  // Draws an initial state from rng, then resets the disturbance source with the same stream; writes the
  // first observation (spec().observation.dim() floats).
  virtual void reset(RandomStream& rng, std::span<float> observation) = 0;
  // Applies `action` (spec().action.dim() floats, clipped to the action box) for one control step.
  virtual StepResult step(std::span<const float> action, std::span<float> observation) = 0;

  // The full internal state (double precision), for tests, evaluation and the robot bridge.
  virtual std::span<const double> state() const = 0;
  // Replaces the state mid-episode (after reset), e.g. to start from a chosen configuration; writes the
  // observation of the new state. Throws std::invalid_argument on a wrong size or non-finite entries.
  virtual void set_state(std::span<const double> state, std::span<float> observation) = 0;
  int steps() const { return steps_; }

 protected:
  DisturbanceSource* disturbance_ = nullptr;
  int steps_ = 0;
  bool done_ = true;  // no episode running: step() refuses
};

}  // namespace hjarl::sim
