#pragma once
// Quadrotor stabilisation (REFERENCE.md 3): hover at (0, 0, 1) from a random start, under disturbance
// torques from the adversary. The rigid body is quadrotor_model.hpp.
//
//   action (4): motor commands in [-1, 1] (clipped), held for one control step (100 Hz)
//   physics: control_substeps (2) physics steps of 5 ms (200 Hz) per control step; at every physics step the
//     adversary is asked for a body torque d (roll, pitch, yaw), clipped to the disturbance bound, the yaw
//     component zeroed unless yaw_disturbance (the reference applies HJ disturbances as roll and pitch torques),
//     then the integrator advances the 13 states and the quaternion is renormalised
//   observation (17): position (3), quaternion (w, x, y, z) (4), velocity (3), body rates (3), last action (4)
//   (body rates, not world-frame rates: REFERENCE.md fix)
//   reward: -|p - (0, 0, 1)| - 1e-4 |a| - 1e-3 |w_b| - 100 on a crash (Euclidean norms, w_b in rad/s)
//   terminated (crash): |roll| or |pitch| > 75 deg, any |body rate| > 1000 deg/s, or z < 0.1 m, checked
//     after every physics step; truncated after 1000 control steps (10 s)
//   initial state: p = (0, 0, 1) + U(+-0.25) per axis; roll, pitch U(+-pi/6), yaw U(+-pi); v U(+-0.1) per axis;
//     roll and pitch rates U(+-200 deg/s), yaw rate U(+-20 deg/s)
//   adversary state (6): (phi, theta, psi, p, q, r), the coordinates of the quadrotor_6d value functions
#include <array>
#include <memory>

#include "hjarl/common/config.hpp"
#include "hjarl/sim/environment.hpp"
#include "hjarl/sim/integrator.hpp"
#include "hjarl/sim/quadrotor_model.hpp"

namespace hjarl::sim {

struct QuadrotorConfig {
  QuadrotorParams params;
  double physics_dt = 0.005;  // 200 Hz
  int control_substeps = 2;   // physics steps per control step: 100 Hz control
  int max_steps = 1000;
  IntegratorConfig integrator;  // default: fixed-step RK4, one step per physics step
  // Disturbance torque bound (N m), the largest the adversary may apply: 2 x the HJ torque bound, the top
  // level of the 21 (0.0 .. 2.0).
  std::array<double, 3> disturbance_bound{1.06e-2, 1.06e-2, 2.86e-4};
  bool yaw_disturbance = false;
  std::array<double, 3> goal{0.0, 0.0, 1.0};
  double crash_penalty = 100.0;
  double max_tilt = 75.0 * 3.14159265358979323846 / 180.0;     // rad
  double max_rate = 1000.0 * 3.14159265358979323846 / 180.0;   // rad/s
  double min_altitude = 0.1;
  // Initial distribution half-widths.
  double init_position = 0.25, init_tilt = 3.14159265358979323846 / 6.0, init_yaw = 3.14159265358979323846,
         init_velocity = 0.1, init_tilt_rate = 200.0 * 3.14159265358979323846 / 180.0,
         init_yaw_rate = 20.0 * 3.14159265358979323846 / 180.0;
};

QuadrotorConfig read_quadrotor_config(const config::Node& node);

class Quadrotor final : public Environment, private OdeSystem {
 public:
  explicit Quadrotor(const QuadrotorConfig& config = {});
  const EnvSpec& spec() const override { return spec_; }
  const QuadrotorConfig& config() const { return config_; }
  void reset(RandomStream& rng, std::span<float> observation) override;
  // = begin_step(action); while (physics_step_pending()) physics_step(); return end_step(observation).
  StepResult step(std::span<const float> action, std::span<float> observation) override;

  // The phases of step(), for stepping many quadrotors in lockstep (VectorEnvironment batches the adversary's
  // value-function queries of every physics step across them). begin_step takes the action; each physics_step
  // asks the adversary with pending_disturbance_query() (the state the previous physics step reached) and
  // advances 5 ms; the step stops early on a crash; end_step computes the reward and writes the observation.
  // Out of order calls throw std::logic_error.
  void begin_step(std::span<const float> action);
  bool physics_step_pending() const;
  DisturbanceQuery pending_disturbance_query() const;
  void physics_step();
  StepResult end_step(std::span<float> observation);

  std::span<const double> state() const override { return state_; }  // 13: p, v, q (w, x, y, z), w_b
  void set_state(std::span<const double> state, std::span<float> observation) override;
  // The disturbance torque of the last physics step (after clipping and the yaw mask).
  std::array<double, 3> last_disturbance() const { return applied_disturbance_; }
  const Integrator& integrator() const { return *integrator_; }
  // The crash rules on a state (true: crashed).
  bool crashed(std::span<const double> state) const;

 private:
  int dim() const override { return kQuadrotorStateDim; }
  void rhs(double t, const double* y, double* ydot) override;
  void observe(std::span<float> observation) const;
  void update_adversary_state();

  QuadrotorConfig config_;
  EnvSpec spec_;
  std::unique_ptr<Integrator> integrator_;
  std::array<double, kQuadrotorStateDim> state_{};
  std::array<double, 6> adversary_state_{};
  std::array<float, 4> last_action_{};
  std::array<float, 17> observation_{};
  // Inputs held over the physics step that the integrator is advancing.
  double thrust_ = 0.0;
  std::array<double, 3> torque_{};
  std::array<double, 3> command_{};
  std::array<double, 3> applied_disturbance_{};
  double time_ = 0.0;
  // The control step in progress (begin_step .. end_step).
  std::array<double, 3> motor_torque_{};
  int substep_ = 0;
  bool step_crashed_ = false;
  bool in_step_ = false;
};

}  // namespace hjarl::sim
