#pragma once
// The attackers of the reach-avoid games (the adversary when the policy is the defender).
//
// SigHjAttacker (REFERENCE.md 1): with V = V_1v1(xA, yA, xD, yD),
//   V < 0 (inside the reach-avoid set: the attacker can win) and grad_A V != 0:  uA = -vA grad_A V_1v1 / |grad_A V_1v1|
//   otherwise:                                                                   uA = -vA grad V_1v0 / |grad V_1v0|
// (outside the set the 1v1 gradient is nearly zero and the attacker would stall), with interpolated
// gradients. "Zero" means a norm below `flat_gradient` (default 1e-2; informative gradients of these
// distance-like values have norms near 1): the reach-avoid and BRT values saturate at min l (about -0.1,
// the destination's centre) everywhere the attacker can already win within the horizon, so their gradients
// vanish on that plateau and their direction is float noise there (measured: |grad| 1e-5 with random
// sign, which made the attacker oscillate at the destination's edge). Where both gradients are flat the
// attacker heads straight for the nearest destination point, which is the exact 1v0 optimal control of a
// single integrator: never a silent zero. How often each rule was used is counted.
//
// DubinsHjAttacker (REFERENCE.md 2): the 3D 1v0 value V(xA, yA, thA), bang-bang turn
//   u = -w_max if dV/dth > 0 else +w_max,
// where |dV/dth| >= flat_gradient; on the saturated plateau of the BRT (every state that reaches the destination
// well within the 15 s horizon has V = min l, so dV/dth is float noise there and bang-bang on its sign drives
// circles) the attacker turns towards the nearest destination point instead, as the scripted attacker.
//
// ScriptedAttacker: straight for the nearest point of the nearest destination: the SIG attacker runs at vA
// towards it; the Dubins attacker turns towards it (turn rate = gain x heading error, saturated).
#include <array>
#include <cstdint>
#include <vector>

#include "hjarl/hj/systems/shapes.hpp"
#include "hjarl/hj/value_function_source.hpp"
#include "hjarl/sim/disturbance_source.hpp"

namespace hjarl::sim {

// Default destination of both games.
inline const std::vector<hj::Rectangle> kDefaultDestinations{{0.6, 0.8, 0.1, 0.3}};

// Unit vector from (x, y) to the nearest point of the nearest rectangle; (0, 0) when (x, y) is inside one.
std::array<double, 2> direction_to_destination(const std::vector<hj::Rectangle>& destinations, double x, double y);

class SigHjAttacker final : public DisturbanceSource {
 public:
  // vf_1v1: sig_1v1 (4D), vf_1v0: sig_1v0 (2D); not owned.
  SigHjAttacker(hj::ValueFunctionSource& vf_1v1, hj::ValueFunctionSource& vf_1v0,
                std::vector<hj::Rectangle> destinations = kDefaultDestinations, double flat_gradient = 1e-2);
  const std::string& name() const override { return name_; }
  void bind(const DisturbanceSpec& spec) override;
  void reset(RandomStream&) override {}
  void disturbance(const DisturbanceQuery& query, std::span<double> d) override;

  enum Rule { kOneVsOne = 0, kOneVsZero = 1, kStraight = 2 };
  // Steps decided by each rule since bind().
  const std::array<std::int64_t, 3>& rule_counts() const { return counts_; }

 private:
  std::string name_ = "hj_attacker";
  hj::ValueFunctionSource& vf_1v1_;
  hj::ValueFunctionSource& vf_1v0_;
  std::vector<hj::Rectangle> destinations_;
  double flat_gradient_;
  double speed_ = 0.0;
  std::array<double, 4> x4_{};
  std::array<double, 2> x2_{};
  hj::ValueQueryOptions options_;
  hj::ValueQueryResult r1v1_, r1v0_;
  std::array<std::int64_t, 3> counts_{};
};

class DubinsHjAttacker final : public DisturbanceSource {
 public:
  // dubins_1v0 (3D), not owned.
  explicit DubinsHjAttacker(hj::ValueFunctionSource& vf_1v0, std::vector<hj::Rectangle> destinations = kDefaultDestinations,
                            double flat_gradient = 1e-3, double turn_gain = 5.0);
  const std::string& name() const override { return name_; }
  void bind(const DisturbanceSpec& spec) override;
  void reset(RandomStream&) override {}
  void disturbance(const DisturbanceQuery& query, std::span<double> d) override;

 private:
  std::string name_ = "hj_attacker";
  hj::ValueFunctionSource& vf_;
  std::vector<hj::Rectangle> destinations_;
  double flat_gradient_, turn_gain_;
  double max_turn_ = 0.0;
  std::array<double, 3> x3_{};
  hj::ValueQueryOptions options_;
  hj::ValueQueryResult result_;
  std::int64_t flat_steps_ = 0;

 public:
  // Steps decided by the heading fallback (flat dV/dth) since bind().
  std::int64_t flat_steps() const { return flat_steps_; }
};

class ScriptedAttacker final : public DisturbanceSource {
 public:
  explicit ScriptedAttacker(std::vector<hj::Rectangle> destinations = kDefaultDestinations, double turn_gain = 5.0);
  const std::string& name() const override { return name_; }
  void bind(const DisturbanceSpec& spec) override;  // reach_avoid_sig or reach_avoid_dubins
  void reset(RandomStream&) override {}
  void disturbance(const DisturbanceQuery& query, std::span<double> d) override;

 private:
  std::string name_ = "scripted";
  std::vector<hj::Rectangle> destinations_;
  double turn_gain_;
  bool dubins_ = false;
  double bound_ = 0.0;
};

}  // namespace hjarl::sim
