# The quadrotor's nominal attitude model (REFERENCE.md section 3): 21 disturbance levels 0.0 .. 2.0,
# disturbance box = level x the torque bound, value = max over 2 s of phi^2 + theta^2 + p^2 + q^2 + r^2.
output_dir: results/value_functions
value_functions:
  - name: quadrotor
    system: quadrotor_6d
    parameters:
      ixx: 1.4e-5
      iyy: 1.4e-5
      izz: 2.17e-5
      torque_bound: [5.3e-3, 5.3e-3, 1.43e-4]
    levels: {from: 0.0, to: 2.0, count: 21}
    grid:
      lo: [-1.3089969389957472, -1.3089969389957472, -1.3089969389957472, -3.141592653589793, -3.141592653589793, -3.141592653589793]
      hi: [1.3089969389957472, 1.3089969389957472, 1.3089969389957472, 3.141592653589793, 3.141592653589793, 3.141592653589793]
      points: [15, 15, 15, 15, 15, 15]
    mode: max_over_time
    time: {horizon: 2.0}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
