# The one-vs-one reach-avoid game with single integrators (REFERENCE.md section 1).
# V < 0: the attacker reaches the destination before it is captured.
output_dir: results/value_functions
value_functions:
  - name: sig_1v1
    system: sig_1v1
    parameters:
      attacker_speed: 1.0
      defender_speed: 1.5
      capture_radius: 0.1
      destinations: [[0.6, 0.8, 0.1, 0.3]]   # [x_min, x_max, y_min, y_max]
      defender_set: disk                     # the HJ model's |v_D| <= 1.5 (box: the authors' per-axis clipping)
    grid: {lo: [-1, -1, -1, -1], hi: [1, 1, 1, 1], points: [45, 45, 45, 45]}
    mode: reach_avoid
    time: {horizon: 2.5}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
  - name: sig_1v0
    system: sig_1v0
    parameters:
      attacker_speed: 1.0
      destinations: [[0.6, 0.8, 0.1, 0.3]]
    grid: {lo: [-1, -1], hi: [1, 1], points: [100, 100]}
    mode: brt
    time: {horizon: 2.0}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
