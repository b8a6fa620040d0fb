#pragma once
// Who turns each robot. The defender: an exported policy (`hjarl train`'s policy folder) or, for rehearsal
// before any policy exists, pure pursuit. The attacker: the HJ controller of REFERENCE.md 2 (bang-bang on the
// 1v0 value function's dV/dth, hjarl_sim's DubinsHjAttacker), straight for the destination (ScriptedAttacker),
// or nobody (manual: a human drives it and the bridge only observes).
//
// Every controller reads the game state s = (xA, yA, thA, xD, yD, thD) in the game frame and returns a turn
// rate in rad/s; the bridge clamps and quantises it afterwards (commands.hpp).
#include <array>
#include <filesystem>
#include <memory>
#include <string>

#include "hjarl/hj/value_function_source.hpp"
#include "hjarl/sim/disturbance_source.hpp"
#include "hjarl/sim/reach_avoid_dubins.hpp"

namespace hjarl::bridge {

using GameState = std::array<double, 6>;

class TurnController {
 public:
  virtual ~TurnController() = default;
  virtual std::string name() const = 0;
  // rad/s; may allocate nothing after construction.
  virtual double turn(const GameState& s) = 0;
};

// Turns the defender towards the attacker: w = clip(gain x wrap(bearing - thD), -max_turn, max_turn).
class PursuitDefender final : public TurnController {
 public:
  explicit PursuitDefender(double max_turn, double gain = 5.0) : max_turn_(max_turn), gain_(gain) {}
  std::string name() const override { return "pursuit"; }
  double turn(const GameState& s) override;

 private:
  double max_turn_, gain_;
};

// An exported policy: dir/manifest.json (format "hjarl-policy" version 1, task reach_avoid_dubins, 6
// observations, 1 action in [-1, 1]), dir/policy.hjnn and, when the manifest names one, the observation
// normaliser. The action is the Gaussian policy's mean (as `hjarl train`'s evaluation), clipped to [-1, 1] and
// scaled by max_turn, as the environment does. Throws std::runtime_error naming the file and what does not fit.
class PolicyDefender final : public TurnController {
 public:
  // arena_half_width: the environment clamps xy observations onto [-h, h] (ReachAvoidDubinsConfig).
  PolicyDefender(const std::filesystem::path& dir, double max_turn, double arena_half_width = 1.1);
  ~PolicyDefender() override;
  std::string name() const override { return name_; }
  double turn(const GameState& s) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string name_;
  double max_turn_;
};

// An attacker of hjarl_sim (any DisturbanceSource of the Dubins game), bound to the game's spec.
class SimAttacker final : public TurnController {
 public:
  // `source` is bound here; `keep` (optional) holds what the source refers to (its value function).
  SimAttacker(std::unique_ptr<sim::DisturbanceSource> source, const sim::ReachAvoidDubinsConfig& game,
              std::shared_ptr<void> keep = {});
  std::string name() const override { return source_->name(); }
  double turn(const GameState& s) override;

 private:
  std::shared_ptr<void> keep_;
  std::unique_ptr<sim::DisturbanceSource> source_;
  std::array<float, 6> observation_{};
  std::array<double, 1> d_{};
  double dt_ = 0.05;
  int step_ = 0;
};

// The HJ attacker on the dubins_1v0 value function file (`hjarl-solver solve --config configs/dubins_game.yaml`).
// Checks that the file's system is dubins_1v0 and names the file otherwise.
std::unique_ptr<TurnController> make_hj_attacker(const std::filesystem::path& value_function,
                                                 const sim::ReachAvoidDubinsConfig& game);
std::unique_ptr<TurnController> make_scripted_attacker(const sim::ReachAvoidDubinsConfig& game);

}  // namespace hjarl::bridge
