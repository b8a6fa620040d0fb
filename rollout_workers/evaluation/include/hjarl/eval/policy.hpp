#pragma once
// What acts in an evaluation: the controlled agent of a task (the game's defender, the quadrotor's or the
// pendulum's controller), deterministic, from the environment's observation and state.
//
//   ExportedPolicy   a policy folder written by `hjarl train` (worker::export_policy): manifest.json,
//                    policy.hjnn (hjarl_nn parameters) and, when the run normalised observations,
//                    observation_normalizer.hjnn; acts with the mean of the Gaussian policy mu(z), z the
//                    normalised observation (clip from the manifest), exactly as the training's evaluation
//   HjDefender       the optimal HJ defender of the SIG game (REFERENCE.md 1), the ground truth every learned
//                    defender is held against: d* = vD grad_D V / |grad_D V| with V = V_1v1 (xA, yA, xD, yD),
//                    the interpolated gradient; action a = d* / vD (a unit vector: the disk |a| <= 1)
//   StandingDefender the action 0 (the defender stands still): a sanity baseline with a known outcome
//
// A Defender is used by one thread at a time (it holds query buffers and network workspaces).
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hjarl/hj/value_function_source.hpp"
#include "hjarl/nn/actor_critic.hpp"
#include "hjarl/rl/running_mean_std.hpp"
#include "hjarl/sim/task_config.hpp"

namespace hjarl::eval {

class Defender {
 public:
  virtual ~Defender() = default;
  virtual const std::string& name() const = 0;
  // Writes the action (act_dim floats) for the environment's observation and full state (Environment::state()).
  virtual void act(std::span<const float> observation, std::span<const double> state, std::span<float> action) = 0;
};

// Thrown for a policy folder that cannot be used; the message names the file and the problem.
class PolicyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ExportedPolicy final : public Defender {
 public:
  // Loads dir/manifest.json and the files it names; checks the format, the dims against the network, the
  // normaliser's dimension. Throws PolicyError naming the file.
  static ExportedPolicy load(const std::filesystem::path& dir);
  // An in-memory policy (tests, or a learner's current model): the normaliser is optional.
  ExportedPolicy(nn::ActorCritic<float> model, std::optional<rl::RunningMeanStd> observation_rms,
                 double observation_clip, std::string name = "policy", std::string task = {});

  const std::string& name() const override { return name_; }
  const std::string& task() const { return task_; }  // the manifest's task ("reach_avoid_sig", ...); may be empty
  const nn::ActorCritic<float>& model() const { return model_; }
  void act(std::span<const float> observation, std::span<const double> state, std::span<float> action) override;
  // The critic V(s) of the (normalised) observation.
  double value(std::span<const float> observation);

 private:
  void normalise(std::span<const float> observation);

  nn::ActorCritic<float> model_;
  std::optional<rl::RunningMeanStd> rms_;
  double clip_;
  std::string name_, task_;
  nn::ActorCriticWorkspace<float> ws_;
  nn::Vector<float> z_;
};

class HjDefender final : public Defender {
 public:
  // vf_1v1: the 4D SIG value function (xA, yA, xD, yD), not owned. Where |grad_D V| < flat_gradient (the
  // saturated plateaus of the reach-avoid value, where the direction is float noise) the defender runs straight
  // at the attacker instead (pure pursuit, the 1v1 analogue of the attacker's straight-line fallback);
  // how often is counted.
  explicit HjDefender(hj::ValueFunctionSource& vf_1v1, double flat_gradient = 1e-2);
  const std::string& name() const override { return name_; }
  void act(std::span<const float> observation, std::span<const double> state, std::span<float> action) override;
  std::int64_t gradient_steps() const { return gradient_steps_; }
  std::int64_t pursuit_steps() const { return pursuit_steps_; }

 private:
  std::string name_ = "hj_defender";
  hj::ValueFunctionSource& vf_;
  double flat_gradient_;
  hj::ValueQueryResult result_;
  std::int64_t gradient_steps_ = 0, pursuit_steps_ = 0;
};

class StandingDefender final : public Defender {
 public:
  const std::string& name() const override { return name_; }
  void act(std::span<const float>, std::span<const double>, std::span<float> action) override;

 private:
  std::string name_ = "standing";
};

// Value functions read from <dir>/<name>.{npy,json}, each file loaded once and shared by the sources returned
// (LocalValueFunction copies share the table). A missing file is an error naming the path and the solve command.
sim::ValueFunctionResolver directory_resolver(const std::filesystem::path& dir);

}  // namespace hjarl::eval
