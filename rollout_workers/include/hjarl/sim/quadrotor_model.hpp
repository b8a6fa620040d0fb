#pragma once
// A Crazyflie-2.x-like quadrotor as a 13-state rigid body (REFERENCE.md 3): the const model of the
// quadrotor environment. Free functions over the model, no state of their own.
//
// State y (13): position p (world, m), velocity v (world, m/s), attitude quaternion q = (w, x, y, z) (body to
// world, unit; no gimbal lock), body rates w_b = (p, q, r) (rad/s). World z points up.
//   p' = v
//   v' = R(q) (0, 0, sum F_i) / m - (0, 0, g)
//   q' = q (x) (0, w_b) / 2
//   w_b' = I^-1 (tau + d - w_b x I w_b),   I = diag(Ixx, Iyy, Izz)
//
// Motors ("X" layout, x forward, y left), motor i at arm/sqrt(2) (sx_i, sy_i):
//   motor 0 (+, +), motor 1 (-, +), motor 2 (-, -), motor 3 (+, -)
//   command a_i in [-1, 1] -> pwm = 30000 + 30000 a_i -> F_i = F_max clip(pwm / 60000, 0, 1),
//   F_max = m g thrust_to_weight / 4
//   tau_x = arm/sqrt(2) (F0 + F1 - F2 - F3),  tau_y = arm/sqrt(2) (-F0 + F1 + F2 - F3)
//   tau_z = -M0 + M1 - M2 + M3 with M_i = 5.96e-3 F_i + 1.56e-5 (alternating spin directions; the constant
//   cancels over the four motors)
// (the layout and signs of gym-pybullet-drones' CF2X, which safe-control-gym uses). kf and km of the
// reference describe the same motors through rpm; with the pwm mapping above they are not needed.
#include <array>

namespace hjarl::sim {

struct QuadrotorParams {
  double mass = 0.027;
  double arm = 0.0397;
  double ixx = 1.4e-5, iyy = 1.4e-5, izz = 2.17e-5;
  double g = 9.8;
  double thrust_to_weight = 2.25;
  double yaw_torque_per_newton = 5.96e-3;
  double yaw_torque_offset = 1.56e-5;

  double max_motor_force() const { return mass * g * thrust_to_weight / 4.0; }
};

inline constexpr int kQuadrotorStateDim = 13;
// Offsets into the 13-state vector.
inline constexpr int kPos = 0, kVel = 3, kQuat = 6, kRate = 10;

// Motor forces (N) of commands a (4, each clipped to [-1, 1]).
void motor_forces(const QuadrotorParams& m, const float* a, double* forces);
// Body torques (N m) of motor forces: (tau_x, tau_y, tau_z).
void motor_torques(const QuadrotorParams& m, const double* forces, double* torque);
// The motor command that holds all four motors at `force` (N): 2 force / F_max - 1.
double command_for_force(const QuadrotorParams& m, double force);

// ydot = f(y) for total thrust (N, along body z) and body torque (N m, control plus disturbance).
void quadrotor_rhs(const QuadrotorParams& m, const double* y, double thrust, const double* torque, double* ydot);

// ZYX Euler angles (roll phi, pitch theta, yaw psi) of a unit quaternion (w, x, y, z), and back.
std::array<double, 3> euler_from_quaternion(const double* q);
std::array<double, 4> quaternion_from_euler(double phi, double theta, double psi);
// Scales q to unit norm.
void normalize_quaternion(double* q);

}  // namespace hjarl::sim
