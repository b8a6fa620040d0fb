#include "hjarl/sim/quadrotor_model.hpp"

#include <algorithm>
#include <cmath>

namespace hjarl::sim {

void motor_forces(const QuadrotorParams& m, const float* a, double* forces) {
  const double fmax = m.max_motor_force();
  for (int i = 0; i < 4; ++i) {
    double ai = std::isfinite(a[i]) ? std::clamp(static_cast<double>(a[i]), -1.0, 1.0) : -1.0;
    const double pwm = 30000.0 + 30000.0 * ai;
    forces[i] = fmax * std::clamp(pwm / 60000.0, 0.0, 1.0);
  }
}

void motor_torques(const QuadrotorParams& m, const double* f, double* torque) {
  const double c = m.arm / std::sqrt(2.0);
  torque[0] = c * (f[0] + f[1] - f[2] - f[3]);
  torque[1] = c * (-f[0] + f[1] + f[2] - f[3]);
  double yaw = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double moment = m.yaw_torque_per_newton * f[i] + m.yaw_torque_offset;
    yaw += (i % 2 == 0) ? -moment : moment;
  }
  torque[2] = yaw;
}

double command_for_force(const QuadrotorParams& m, double force) { return 2.0 * force / m.max_motor_force() - 1.0; }

void quadrotor_rhs(const QuadrotorParams& m, const double* y, double thrust, const double* torque, double* ydot) {
  const double* v = y + kVel;
  const double* q = y + kQuat;
  const double* w = y + kRate;
  // R(q) is taken of the normalised q: between renormalisations the integrator lets |q| drift by O(h^5).
  const double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  const double s = 2.0 / n2;
  const double qw = q[0], qx = q[1], qy = q[2], qz = q[3];
  const double a = thrust / m.mass;
  ydot[0] = v[0];
  ydot[1] = v[1];
  ydot[2] = v[2];
  // Third column of R(q): the body z axis in the world frame.
  ydot[3] = a * s * (qx * qz + qw * qy);
  ydot[4] = a * s * (qy * qz - qw * qx);
  ydot[5] = a * (1.0 - s * (qx * qx + qy * qy)) - m.g;
  ydot[6] = 0.5 * (-qx * w[0] - qy * w[1] - qz * w[2]);
  ydot[7] = 0.5 * (qw * w[0] + qy * w[2] - qz * w[1]);
  ydot[8] = 0.5 * (qw * w[1] - qx * w[2] + qz * w[0]);
  ydot[9] = 0.5 * (qw * w[2] + qx * w[1] - qy * w[0]);
  const double lx = m.ixx * w[0], ly = m.iyy * w[1], lz = m.izz * w[2];  // angular momentum I w
  ydot[10] = (torque[0] - (w[1] * lz - w[2] * ly)) / m.ixx;
  ydot[11] = (torque[1] - (w[2] * lx - w[0] * lz)) / m.iyy;
  ydot[12] = (torque[2] - (w[0] * ly - w[1] * lx)) / m.izz;
}

std::array<double, 3> euler_from_quaternion(const double* q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double phi = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
  const double theta = std::asin(std::clamp(2.0 * (w * y - z * x), -1.0, 1.0));
  const double psi = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
  return {phi, theta, psi};
}

std::array<double, 4> quaternion_from_euler(double phi, double theta, double psi) {
  const double cr = std::cos(phi / 2), sr = std::sin(phi / 2);
  const double cp = std::cos(theta / 2), sp = std::sin(theta / 2);
  const double cy = std::cos(psi / 2), sy = std::sin(psi / 2);
  return {cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
          cr * cp * sy - sr * sp * cy};
}

void normalize_quaternion(double* q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (int i = 0; i < 4; ++i) q[i] /= n;
}

}  // namespace hjarl::sim
