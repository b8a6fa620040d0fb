#pragma once
// The hook of learned adversaries (RARL, RAP): the disturbance is whatever the caller set before the step,
// typically an adversary network's output. The network reads the environment's observation (the same one the
// protagonist sees: DisturbanceSpec::observation_dim numbers); no network code lives here.
//
//   set_action(a)   a in [-1, 1]^k, k = spec.disturbance.dim(): held for the whole control step (every physics
//                   step of it) and for the following steps until set again
//   disturbance()   d_i = clip(a_i, -1, 1) x high_i (NaN entries give 0, the box centre: a broken network must
//                   not turn into a NaN state); the environment then clips d to its own set, so for the SIG
//                   game (the attacker's velocity, a disk of radius vA) a = (1, 1) becomes vA (1, 1) / sqrt 2.
#include <span>
#include <string>
#include <vector>

#include "hjarl/sim/disturbance_source.hpp"

namespace hjarl::sim {

class ExternalDisturbance final : public DisturbanceSource {
 public:
  const std::string& name() const override { return name_; }
  void bind(const DisturbanceSpec& spec) override;  // sizes the action to spec.disturbance.dim(), zero
  // The action stays across episode resets: the caller sets the action of every step, including the first.
  void reset(RandomStream&) override {}
  void disturbance(const DisturbanceQuery& query, std::span<double> d) override;

  // Copies `action` (dim() floats; std::invalid_argument otherwise, or before bind()). Allocates nothing.
  void set_action(std::span<const float> action);
  std::span<const float> action() const { return action_; }
  int dim() const { return static_cast<int>(action_.size()); }
  // The observation the last disturbance() call was given (what the adversary network should have read).
  std::span<const float> last_observation() const { return last_observation_; }

 private:
  std::string name_ = "external";
  std::vector<float> action_;
  std::vector<double> high_;
  std::vector<float> last_observation_;
};

}  // namespace hjarl::sim
